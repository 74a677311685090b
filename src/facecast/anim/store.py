"""Curves ↔ the plain key arrays a take stores (:class:`facecast.takes.CurveSet`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from facecast.anim.bake import Baked
from facecast.anim.curves import LINEAR, Curve
from facecast.takes.curveset import CurveSet

__all__ = ["curves_from_baked", "curves_from_set", "sample", "set_from_curves"]


def set_from_curves(
    curves: Mapping[str, Curve], fps: float, meta: dict[str, Any] | None = None
) -> CurveSet:
    names = tuple(curves)
    lens = [len(curves[n]) for n in names]
    offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)

    def cat(attr: str, shape: tuple = ()) -> np.ndarray:
        parts = [getattr(curves[n], attr) for n in names]
        return np.concatenate(parts) if parts else np.zeros((0, *shape))

    return CurveSet(
        fps=float(fps),
        channels=names,
        offsets=offsets,
        x=cat("x"),
        y=cat("y"),
        interp=cat("interp").astype(np.int8),
        left=cat("left", (2,)).reshape(-1, 2),
        right=cat("right", (2,)).reshape(-1, 2),
        auto=cat("auto").astype(bool),
        meta=dict(meta or {}),
    )


def curves_from_set(cs: CurveSet) -> dict[str, Curve]:
    out = {}
    for name in cs.channels:
        a = cs.channel(name)
        out[name] = Curve(a["x"], a["y"], a["interp"], a["left"], a["right"], a["auto"])
    return out


def curves_from_baked(baked: Baked) -> dict[str, Curve]:
    """One linear key per frame per channel (exact at every frame)."""
    x = baked.frames.astype(np.float64)
    return {
        name: Curve(x, baked.values[:, c], np.full(len(x), LINEAR, np.int8))
        for c, name in enumerate(baked.channels)
    }


def sample(
    curves: Mapping[str, Curve], frames: np.ndarray, channels: Sequence[str] | None = None
) -> np.ndarray:
    """(K, C) values of the curves at ``frames``."""
    names = list(channels or curves)
    return np.stack([curves[n].evaluate(frames) for n in names], axis=1)
