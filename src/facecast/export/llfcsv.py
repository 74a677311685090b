"""A take as a Live Link Face take CSV (the iPhone app's format, capture-protocols §6), so other
tools read facecast takes: ``Timecode,BlendshapeCount`` then the 61 values by the app's header
names (its own column order), one row per raw frame. The timecode continues an imported take's
start timecode at its rate (``frames.source``: ``start_timecode``, ``timecode_fps``), else it runs
from 00:00:00:00 at 60 fps."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np

from facecast.channels import conversion_matrix, get_schema
from facecast.errors import FacecastError
from facecast.sources.livelinkface import SCHEMA, angles_from_pose, timecode_seconds
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["CSV_ORDER", "write_llf_csv"]

#: The app's column order (JawRight before JawLeft, MouthRight before MouthLeft).
_SWAP = {
    "JawLeft": "JawRight",
    "JawRight": "JawLeft",
    "MouthLeft": "MouthRight",
    "MouthRight": "MouthLeft",
}
CSV_ORDER = tuple(_SWAP.get(n, n) for n in get_schema(SCHEMA).channels)


def _timecode(t: float, start: float, fps: float = 60.0) -> str:
    frames = round((start + t) * fps * 1000.0) / 1000.0  # sub-frame to 3 decimals, as the app
    whole = int(np.floor(frames))
    sub = frames - whole
    ss, ff = divmod(whole, round(fps))
    mm, ss = divmod(ss, 60)
    hh, mm = divmod(mm, 60)
    return f"{hh:02d}:{mm:02d}:{ss:02d}:{ff:02d}.{round(sub * 1000) % 1000:03d}"


def _start(source: dict) -> tuple[float, float]:
    """The timecode rate and the start time (seconds) of an imported take, else 60 and 0."""
    fps = source.get("timecode_fps", 60.0)
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 0 < fps <= 1000:
        fps = 60.0
    try:
        return float(fps), timecode_seconds(str(source.get("start_timecode", "")), fps)
    except ValueError:
        return float(fps), 0.0


def write_llf_csv(take: Take, path: str | os.PathLike) -> Path:
    """Write the take's raw frames (atomically)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    f = take.frames
    schema = get_schema(SCHEMA)
    if f.schema.id == SCHEMA:
        values = f.weights.astype(np.float64)
    else:
        values = np.zeros((len(f), 61))
        values[:, :52] = (f.weights @ conversion_matrix(f.schema, SCHEMA))[:, :52]
        values[:, 52:] = angles_from_pose(f.head_rotation, f.eyes)
    order = [schema.index[n] for n in CSV_ORDER]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["Timecode", "BlendshapeCount", *CSV_ORDER])
    fps, start = _start(f.source)
    for i in range(len(f)):
        code = _timecode(float(f.time[i]), start, fps)
        w.writerow([code, 61, *(f"{v:.10f}" for v in values[i, order])])
    return write_atomic(path, out.getvalue())
