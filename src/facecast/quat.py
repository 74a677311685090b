"""Quaternion helpers on arrays, (w, x, y, z) order, frames first."""

from __future__ import annotations

import numpy as np

__all__ = ["axis_angle", "multiply"]


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a ⊗ b``.

    Parameters
    ----------
    a, b : (..., 4) float
        Quaternions (w, x, y, z); broadcast against each other.

    Returns
    -------
    (..., 4) float64
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def axis_angle(axis: str, angle: np.ndarray) -> np.ndarray:
    """Rotations by ``angle`` radians about the coordinate axis ``"x"``, ``"y"`` or ``"z"``.

    Parameters
    ----------
    axis : {"x", "y", "z"}
    angle : (F,) float
        Radians.

    Returns
    -------
    (F, 4) float64
    """
    angle = np.asarray(angle, dtype=np.float64)
    out = np.zeros((*angle.shape, 4))
    out[..., 0] = np.cos(angle / 2)
    out[..., 1 + "xyz".index(axis)] = np.sin(angle / 2)
    return out
