"""Rig channel values as CSV: ``time,tracked`` then one column per rig channel, a row per frame."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.csvtable import write_csv_table
from facecast.formats.base import Format
from facecast.retarget.engine import RigFrames

__all__ = ["FORMATS", "write_rig_csv"]


def write_rig_csv(frames: RigFrames, path: str | os.PathLike) -> Path:
    """Write ``frames`` as CSV, atomically.

    Times have microsecond precision; values are written with 9 significant digits, enough to
    read every float32 back exactly.
    """
    table = np.empty((len(frames), 2 + len(frames.channels)), dtype=np.float64)
    table[:, 0] = frames.time
    table[:, 1] = frames.tracked
    table[:, 2:] = frames.values
    fmt = ["%.6f", "%d"] + ["%.9g"] * len(frames.channels)
    return write_csv_table(path, ["time", "tracked", *frames.channels], table, fmt)


FORMATS = (
    Format(
        "rig-csv",
        (".csv",),
        "rig channel values: time, tracked, one column per rig channel",
        writes="rig channels (facecast retarget)",
    ),
)
