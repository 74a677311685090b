"""Rig curves as plain key arrays, stored in a take (the ``curves/`` part of a ``.fctake``).

All channels' keys are concatenated; ``offsets[c]:offsets[c+1]`` are channel c's keys. The arrays
mirror Blender's keyframe points: frame, value, interpolation (0 constant, 1 linear, 2 Bézier) and
the two handles. :mod:`facecast.anim` evaluates and edits them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from facecast.checks import frame_rate
from facecast.errors import TakeError

__all__ = ["CURVE_ARRAYS", "CurveSet"]

CURVE_ARRAYS = ("offsets", "x", "y", "interp", "left", "right", "auto")


@dataclass(frozen=True, eq=False)
class CurveSet:
    """Keys of every rig channel of a take.

    Attributes
    ----------
    fps : float — scene frame rate the frames refer to
    channels : tuple of str — rig channel names
    offsets : (C + 1,) int64
    x, y : (N,) float64 — key frames and values
    interp : (N,) int8
    left, right : (N, 2) float64 — handles
    auto : (N,) bool — auto-clamped handles (recomputed on edit)
    meta : dict — rig, mapping, how the curves were made (bake, simplify, max error)
    """

    fps: float
    channels: tuple[str, ...]
    offsets: np.ndarray
    x: np.ndarray
    y: np.ndarray
    interp: np.ndarray
    left: np.ndarray
    right: np.ndarray
    auto: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check shapes, kinds and values (the arrays may come from a damaged file).

        Raises
        ------
        TakeError
            A frame rate that is not a positive number, offsets that do not index the keys,
            arrays of the wrong shape or kind, non-finite keys or handles, unknown interpolation,
            keys of a channel not in increasing frame order.
        """
        fps = self.fps
        if isinstance(fps, bool) or not isinstance(fps, (int, float, np.number)):
            raise TakeError(f"curve frame rate {fps!r} is not a number")
        frame_rate(fps, "the curves' frame rate", TakeError)
        if not all(isinstance(c, str) for c in self.channels):
            raise TakeError("curve channels are not names")
        off = np.asarray(self.offsets)
        if off.shape != (len(self.channels) + 1,) or off.dtype.kind not in "iu":
            raise TakeError("curve offsets do not match their channels")
        if len(off) and (off[0] != 0 or (np.diff(off) < 0).any()):
            raise TakeError("curve offsets do not run from 0 upwards")
        n = int(off[-1]) if len(off) else 0
        shapes = {"x": (n,), "y": (n,), "interp": (n,), "left": (n, 2), "right": (n, 2),
                  "auto": (n,)}  # fmt: skip
        for name, shape in shapes.items():
            a = np.asarray(getattr(self, name))
            if a.shape != shape or a.dtype.kind not in "biuf":
                raise TakeError(f"curve array {name} has shape {a.shape}, not {shape}")
            if a.dtype.kind == "f" and not np.isfinite(a).all():
                raise TakeError(f"curve array {name} holds non-finite numbers")
        if n and not np.isin(self.interp, (0, 1, 2)).all():
            raise TakeError("curve interpolation is not 0, 1 or 2")
        inside = np.ones(max(n - 1, 0), dtype=bool)  # neighbours within one channel
        starts = off[1:-1] - 1
        inside[starts[(starts >= 0) & (starts < n - 1)]] = False
        if (np.diff(np.asarray(self.x, dtype=np.float64))[inside] <= 0).any():
            raise TakeError("curve keys are not in increasing frame order")

    @property
    def keys(self) -> int:
        """Total number of keys."""
        return len(self.x)

    def channel(self, name: str) -> dict[str, np.ndarray]:
        """The key arrays of one channel."""
        c = self.channels.index(name)
        a, b = int(self.offsets[c]), int(self.offsets[c + 1])
        return {k: getattr(self, k)[a:b] for k in ("x", "y", "interp", "left", "right", "auto")}

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in CURVE_ARRAYS}
