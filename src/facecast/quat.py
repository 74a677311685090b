"""Quaternion helpers on arrays, (w, x, y, z) order, frames first."""

from __future__ import annotations

import numpy as np

__all__ = ["axis_angle", "multiply", "yaw_pitch_roll"]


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


def yaw_pitch_roll(q: np.ndarray) -> np.ndarray:
    """(F, 3) yaw, pitch, roll in radians of (F, 4) head quaternions (w, x, y, z), for the head
    built as ``R = R_y(yaw) · R_x(pitch) · R_z(roll)`` (the Live Link Face convention facecast
    uses; the inverse of composing :func:`axis_angle` rotations in that order):
    pitch = asin(−R[1, 2]), yaw = atan2(R[0, 2], R[2, 2]), roll = atan2(R[1, 0], R[1, 1])."""
    w, x, y, z = np.atleast_2d(np.asarray(q, dtype=np.float64)).T
    r12 = 2 * (y * z - w * x)
    r02 = 2 * (x * z + w * y)
    r22 = 1 - 2 * (x * x + y * y)
    r10 = 2 * (x * y + w * z)
    r11 = 1 - 2 * (x * x + z * z)
    return np.stack(
        [np.arctan2(r02, r22), np.arcsin(np.clip(-r12, -1, 1)), np.arctan2(r10, r11)], axis=1
    )
