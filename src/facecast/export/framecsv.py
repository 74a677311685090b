"""Frames as a generic frame CSV: ``time,tracked`` then the schema's channels (round-trips)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.export.tablecsv import write_csv_table
from facecast.frames import FrameBatch
from facecast.sources.genericcsv import POSE_COLUMNS

__all__ = ["write_frames_csv"]


def write_frames_csv(batch: FrameBatch, path: str | os.PathLike) -> Path:
    """Write ``batch`` in the generic frame CSV format (with its pose columns), atomically."""
    table = np.column_stack(
        [
            batch.time,
            batch.tracked,
            batch.weights.astype(np.float64),
            batch.head_rotation,
            batch.head_translation,
            batch.eyes,
        ]
    )
    pose = [c for cols in POSE_COLUMNS.values() for c in cols]
    fmt = ["%.6f", "%d"] + ["%.9g"] * (len(batch.channels) + len(pose))
    return write_csv_table(path, ["time", "tracked", *batch.channels, *pose], table, fmt)
