"""Rig curves as plain key arrays, stored in a take (the ``curves/`` part of a ``.fctake``).

All channels' keys are concatenated; ``offsets[c]:offsets[c+1]`` are channel c's keys. The arrays
mirror Blender's keyframe points: frame, value, interpolation (0 constant, 1 linear, 2 Bézier) and
the two handles. :mod:`facecast.anim` evaluates and edits them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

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
        n = int(self.offsets[-1]) if len(self.offsets) else 0
        if len(self.offsets) != len(self.channels) + 1 or len(self.x) != n:
            raise ValueError("curve arrays do not match their channels")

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
