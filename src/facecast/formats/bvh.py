"""BVH motion for the head, jaw and eyes (the bones of the face board), sampled from the take's
curves: ROOT head (Neck rotation), JOINT jaw (opening from ``PJaw.z`` — 20° at full travel,
judged — and side from ``Jaw.rot_z``), JOINT eye_L / eye_R (gaze). Rotations in degrees, channel
order Zrotation Xrotation Yrotation, Y up; offsets in centimetres from the MakeHuman joints."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.errors import FacecastError, TakeError
from facecast.formats.base import Format
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["FORMATS", "write_bvh"]

JAW_OPEN_DEG = 20.0


def _zxy(q: np.ndarray) -> np.ndarray:
    """Euler Z, X, Y (degrees) of w x y z quaternions, for R = Rz Rx Ry."""
    w, x, y, z = q.T
    sx = np.clip(2 * (w * x + y * z), -1, 1)
    xr = np.arcsin(sx)
    zr = np.arctan2(2 * (w * z - x * y), 1 - 2 * (x * x + z * z))
    yr = np.arctan2(2 * (w * y - x * z), 1 - 2 * (x * x + y * y))
    return np.degrees(np.stack([zr, xr, yr], axis=1))


def write_bvh(take: Take, path: str | os.PathLike, fps: float | None = None) -> Path:
    from facecast.anim.ops import sampled_table

    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")
    cols, table = sampled_table(take, fps)
    rate = fps or take.curves.fps

    def col(name: str, default: float = 0.0) -> np.ndarray:
        return table[:, cols.index(name)] if name in cols else np.full(len(table), default)

    q = np.stack([col("head.qw", 1.0), col("head.qx"), col("head.qy"), col("head.qz")], axis=1)
    q /= np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    head = _zxy(q)
    jaw = np.stack(
        [col("Jaw.rot_z"), 4 * col("PJaw.z") * JAW_OPEN_DEG, np.zeros(len(table))], axis=1
    )
    eyes = [
        np.stack([np.zeros(len(table)), col(f"eye_{s}.pitch"), col(f"eye_{s}.yaw")], axis=1)
        for s in "LR"
    ]
    lines = [
        "HIERARCHY",
        "ROOT head",
        "{",
        "  OFFSET 0.0 0.0 0.0",
        "  CHANNELS 3 Zrotation Xrotation Yrotation",
        "  JOINT jaw",
        "  {",
        "    OFFSET 0.0 3.0 1.5",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    End Site",
        "    {",
        "      OFFSET 0.0 -3.0 7.0",
        "    }",
        "  }",
    ]
    for side, x in (("L", 3.08), ("R", -3.08)):
        lines += [
            f"  JOINT eye_{side}",
            "  {",
            f"    OFFSET {x} 13.9 12.5",
            "    CHANNELS 3 Zrotation Xrotation Yrotation",
            "    End Site",
            "    {",
            "      OFFSET 0.0 0.0 1.2",
            "    }",
            "  }",
        ]
    lines += ["}", "MOTION", f"Frames: {len(table)}", f"Frame Time: {1.0 / rate:.6f}"]
    motion = np.concatenate([head, jaw, *eyes], axis=1)
    lines += [" ".join(f"{v:.4f}" for v in row) for row in motion]
    return write_atomic(path, "\n".join(lines) + "\n")


FORMATS = (Format("bvh", (".bvh",), "BVH motion of head, jaw and eyes", write=write_bvh),)
