"""Drivers: rig channel values → shape weights, ``weight = clamp(k · value, lo, hi)`` per driver
(MHX convention, mhx-face-panel.md §3); several drivers of one shape add, and the sum is clamped to
[0, 1] as a Blender shape key slider does. Vectorised over frames."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from facecast.errors import RigError
from facecast.rig.model import ControlRig

__all__ = ["DriverMatrix"]


@dataclass(frozen=True, eq=False)
class DriverMatrix:
    """The rig's drivers compiled for a list of shape names.

    Attributes
    ----------
    channels : (D,) intp — rig channel of each driver
    k, lo, hi : (D,) float32
    target : (D, S) float32 — one-hot: which shape each driver adds to
    """

    rig: ControlRig
    shapes: tuple[str, ...]
    channels: np.ndarray
    k: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    target: np.ndarray

    @classmethod
    def build(cls, rig: ControlRig, shapes: Sequence[str]) -> DriverMatrix:
        index = {s: i for i, s in enumerate(shapes)}
        missing = sorted({d.shape for d in rig.drivers} - set(index))
        if missing:
            raise RigError(f"rig {rig.id} drives shapes the character lacks: {', '.join(missing)}")
        target = np.zeros((len(rig.drivers), len(shapes)), np.float32)
        for i, d in enumerate(rig.drivers):
            target[i, index[d.shape]] = 1.0
        return cls(
            rig=rig,
            shapes=tuple(shapes),
            channels=np.array([rig.index[d.channel] for d in rig.drivers], dtype=np.intp),
            k=np.array([d.k for d in rig.drivers], np.float32),
            lo=np.array([d.min for d in rig.drivers], np.float32),
            hi=np.array([d.max for d in rig.drivers], np.float32),
            target=target,
        )

    def shape_weights(self, values: np.ndarray) -> np.ndarray:
        """(F, C) rig values → (F, S) shape weights in [0, 1]."""
        v = np.atleast_2d(np.asarray(values, dtype=np.float32))
        terms = np.clip(v[:, self.channels] * self.k, self.lo, self.hi)
        return np.clip(terms @ self.target, 0.0, 1.0)

    def linear_parts(self) -> tuple[np.ndarray, np.ndarray]:
        """The drivers as linear maps of the positive and negative parts of each channel.

        Returns ``(P, N)``, each (C, S): for values whose drivers stay inside their ranges and
        start at 0, ``weights = max(v, 0) @ P + max(−v, 0) @ N`` (the basis of the solver).
        """
        c = len(self.rig.channels)
        pos = np.zeros((c, len(self.shapes)), np.float32)
        neg = np.zeros_like(pos)
        for i, (ch, k) in enumerate(zip(self.channels, self.k, strict=True)):
            s = self.target[i].argmax()
            if k > 0:
                pos[ch, s] += k
            else:
                neg[ch, s] += -k
        return pos, neg
