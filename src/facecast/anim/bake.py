"""Baking: a take's raw stream → rig values sampled at the scene frame rate.

The raw frames are retargeted (every step of the mapping, including the hold of untracked frames),
then resampled at ``k / fps`` by their **source timestamps**, not by arrival: between two frames
the values are interpolated linearly; across a gap longer than ``max_gap`` seconds the last pose is
held (the retargeter's rule for missing tracking). An optional One-Euro filter (Casiez, Roussel &
Vogel, CHI 2012) smooths jitter, off by default.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facecast.checks import frame_rate
from facecast.errors import TakeError
from facecast.retarget.engine import Retargeter
from facecast.rig import ControlRig
from facecast.takes import Take

__all__ = ["Baked", "OneEuro", "bake", "bake_direct", "one_euro", "resample"]


@dataclass(frozen=True)
class OneEuro:
    """One-Euro filter parameters: ``min_cutoff`` (Hz) sets smoothing at rest, ``beta`` how fast
    the cut-off rises with speed (per rig unit per second), ``d_cutoff`` (Hz) filters the speed."""

    min_cutoff: float = 1.0
    beta: float = 0.7
    d_cutoff: float = 1.0


@dataclass(frozen=True)
class Baked:
    """Rig values at every frame.

    Attributes
    ----------
    fps : float
    frames : (K,) int — frame numbers from 0
    values : (K, C) float32 — one column per rig channel
    rig : ControlRig
    mapping : str
    """

    fps: float
    frames: np.ndarray
    values: np.ndarray
    rig: ControlRig
    mapping: str

    @property
    def channels(self) -> tuple[str, ...]:
        return self.rig.channels

    @property
    def time(self) -> np.ndarray:
        return self.frames / self.fps


def resample(time: np.ndarray, values: np.ndarray, at: np.ndarray, max_gap: float) -> np.ndarray:
    """Values (N, C) known at ``time`` (N,), sampled at ``at`` (K,): linear between neighbours
    closer than ``max_gap`` seconds, else the previous value held."""
    time = np.asarray(time, dtype=np.float64)
    idx = np.clip(np.searchsorted(time, at, side="right") - 1, 0, len(time) - 1)
    nxt = np.minimum(idx + 1, len(time) - 1)
    span = time[nxt] - time[idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where((span > 0) & (span <= max_gap), (at - time[idx]) / span, 0.0)
    w = np.clip(w, 0.0, 1.0)[:, None]
    return (values[idx] * (1 - w) + values[nxt] * w).astype(np.float32)


def one_euro(values: np.ndarray, fps: float, p: OneEuro) -> np.ndarray:
    """One-Euro filter over frames, all channels at once.

    Sequential by nature (each output depends on the previous one): this is the one loop over
    frames in the module, vectorised across channels.
    """
    x = np.asarray(values, dtype=np.float64)
    out = np.empty_like(x)
    if not len(x):
        return out.astype(np.float32)
    dt = 1.0 / fps

    def alpha(cutoff):
        tau = 1.0 / (2 * np.pi * cutoff)
        return 1.0 / (1.0 + tau / dt)

    prev = x[0]
    dprev = np.zeros_like(prev)
    out[0] = prev
    a_d = alpha(p.d_cutoff)
    for k in range(1, len(x)):
        dx = (x[k] - prev) / dt
        dprev = a_d * dx + (1 - a_d) * dprev
        a = alpha(p.min_cutoff + p.beta * np.abs(dprev))
        prev = a * x[k] + (1 - a) * prev
        out[k] = prev
    return out.astype(np.float32)


def bake(
    take: Take,
    mapping: str = "paper",
    rig: ControlRig | str | None = None,
    fps: float = 30.0,
    max_gap: float | None = None,
    filter: OneEuro | None = None,
) -> Baked:
    """Bake a take onto the rig at ``fps`` (see module docstring).

    Raises
    ------
    TakeError
        An empty take or a frame rate that is not positive.
    """
    k, gap = _frames(take, fps, max_gap)
    retargeter = Retargeter(mapping, rig)
    rig_frames = retargeter.process(take.frames)
    values = resample(rig_frames.time, rig_frames.values, k / fps, gap)
    if filter is not None:
        values = one_euro(values, fps, filter)
    return Baked(float(fps), k, values, rig_frames.rig, retargeter.mapping.id)


def bake_direct(
    take: Take, fps: float = 30.0, schema: str = "arkit52", max_gap: float | None = None
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """The take's tracker weights themselves at every frame, bypassing mapping and rig: the
    weights converted to ``schema`` through the channel tables and clamped to [0, 1], untracked
    frames holding the last tracked pose, resampled at ``k / fps`` as :func:`bake` does (the
    frame range is :func:`bake`'s). The ``--direct`` render drives the character's shapes with it.

    Returns
    -------
    frames : (K,) int
    values : (K, C) float32
    channels : the schema's channel names (C)
    """
    from facecast.channels import get_schema

    k, gap = _frames(take, fps, max_gap)
    f = take.frames
    w = f.weights_in(schema)
    tracked = np.asarray(f.tracked, bool)
    if tracked.any():
        last = np.maximum.accumulate(np.where(tracked, np.arange(len(f)), -1))
        w = w[np.where(last >= 0, last, int(np.flatnonzero(tracked)[0]))]
    return k, resample(f.time, w, k / fps, gap), get_schema(schema).channels


def _frames(take: Take, fps: float, max_gap: float | None) -> tuple[np.ndarray, float]:
    """The frame numbers a bake of ``take`` at ``fps`` covers, and the gap beyond which a pose is
    held (2.5 frames by default). Raises TakeError for an empty take or a rate that is not
    positive."""
    frame_rate(fps, "the frame rate (--fps)", TakeError)
    if not len(take):
        raise TakeError("the take has no frames")
    k = np.arange(int(np.floor(take.frames.time[-1] * fps + 1e-9)) + 1)
    return k, 2.5 / fps if max_gap is None else max_gap
