"""A take's raw stream as CSV: ``time,tracked,head_qw,head_qx,head_qy,head_qz,eye_left_pitch,
eye_left_yaw,eye_right_pitch,eye_right_yaw`` then the source schema's channels in the schema's
order — a generic frame CSV (:mod:`facecast.formats.framecsv`, the same pose column names), so
``take import`` reads it back."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.csvtable import write_csv_table
from facecast.formats.base import Format
from facecast.formats.framecsv import POSE_COLUMNS
from facecast.takes import Take

__all__ = ["FORMATS", "RAW_COLUMNS", "write_raw_csv"]

RAW_COLUMNS = ("time", "tracked", *POSE_COLUMNS["head_rotation"], *POSE_COLUMNS["eyes"])


def write_raw_csv(take: Take, path: str | os.PathLike) -> Path:
    """Write the raw frames of ``take`` (atomically)."""
    f = take.frames
    table = np.column_stack(
        [f.time, f.tracked, f.head_rotation, f.eyes, f.weights.astype(np.float64)]
    )
    fmt = ["%.6f", "%d"] + ["%.9g"] * (8 + len(f.channels))
    return write_csv_table(path, [*RAW_COLUMNS, *f.channels], table, fmt)


FORMATS = (
    Format(
        "raw-csv",
        (".csv",),
        "the raw stream as CSV: time, tracked, head and eye pose, the source schema's channels",
        writes="a take's raw frames (export --raw)",
    ),
)
