"""The Live Link Face take CSV (the iPhone app's format, capture-protocols §6), read and written.

Reading: ``Timecode``, a count column (``BlendShapeCount`` or ``BlendshapeCount``) and 61 value
columns whose order differs from the UDP packet: columns are always mapped by header name,
case-insensitively. Frames come out in the ``livelinkface61`` schema (the 9 angle channels kept as
received) with ``head_rotation`` and ``eyes`` filled from the angles.

Writing (so other tools read facecast takes): ``Timecode,BlendshapeCount`` then the 61 values by
the app's header names (its own column order), one row per raw frame. The timecode continues an
imported take's start timecode at its rate (``frames.source``: ``start_timecode``,
``timecode_fps``), else it runs from 00:00:00:00 at 60 fps.
"""

from __future__ import annotations

import csv
import io
import os
import re
from pathlib import Path

import numpy as np

from facecast.channels import conversion_matrix, get_schema
from facecast.csvtable import (
    Table,
    check_never_backwards,
    check_row_lengths,
    numeric_columns,
    read_table,
)
from facecast.errors import FacecastError, InputFileError
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.sources.livelinkface import SCHEMA, angles_from_pose, pose_from_angles
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = [
    "CSV_ORDER",
    "FORMATS",
    "frames_from_table",
    "is_take_header",
    "read_take_csv",
    "timecode_seconds",
    "write_llf_csv",
]

COUNT_COLUMNS = ("blendshapecount",)
_TIMECODE = re.compile(r"^\s*(\d+):(\d{1,2}):(\d{1,2})[:;](\d+)(\.\d+)?\s*$")


def is_take_header(header: list[str]) -> bool:
    """True for a Live Link Face take CSV header (``Timecode`` first, a count column)."""
    low = [h.strip().lower() for h in header]
    return bool(low) and low[0] == "timecode" and any(h in COUNT_COLUMNS for h in low)


def timecode_seconds(code: str, fps: float = 60.0) -> float:
    """``HH:MM:SS:FF[.fff]`` → seconds: ``(HH·60 + MM)·60 + SS + (FF + .fff) / fps``.

    The ``.fff`` fraction is the sub-frame (capture-protocols.md §6), not milliseconds.

    Raises
    ------
    ValueError
        If ``code`` is not a timecode.
    """
    m = _TIMECODE.match(code)
    if not m:
        raise ValueError(code)
    hh, mm, ss, ff = (int(m.group(i)) for i in range(1, 5))
    sub = float(m.group(5)) if m.group(5) else 0.0
    if mm > 59 or ss > 59 or ff >= fps:
        raise ValueError(code)
    return (hh * 60 + mm) * 60 + ss + (ff + sub) / fps


def read_take_csv(path: str | os.PathLike, *, fps: float = 60.0) -> FrameBatch:
    """Read a Live Link Face take CSV into ``livelinkface61`` frames.

    Accepts 61 or 52 value columns (missing channels read 0), either count-column spelling, any
    column order; skips blank and short rows (a truncated last line). Time is relative to the
    first row; the first timecode is kept in ``source["start_timecode"]``.

    Raises
    ------
    InputFileError
        Unknown columns, bad timecodes or cells, naming file, row and column.
    """
    return frames_from_table(read_table(path), fps)


def frames_from_table(table: Table, fps: float = 60.0) -> FrameBatch:
    """Frames from an already parsed take CSV table."""
    table = check_row_lengths(table, skip_short=True)
    schema = get_schema(SCHEMA)
    by_lower = {c.lower(): c for c in schema.channels}
    value_cols, targets = [], []
    for j, name in enumerate(table.header):
        low = name.lower()
        if j == 0 or low in COUNT_COLUMNS:
            continue
        if low not in by_lower:
            raise InputFileError(
                "not a Live Link Face channel", file=table.path, row=1, column=name
            )
        value_cols.append(j)
        targets.append(schema.index[by_lower[low]])
    times = np.empty(len(table.rows))
    for i, row in enumerate(table.rows):
        try:
            times[i] = timecode_seconds(row[0], fps)
        except ValueError:
            raise InputFileError(
                f"{row[0].strip()!r} is not a timecode HH:MM:SS:FF[.fff]",
                file=table.path,
                row=table.line_numbers[i],
                column=table.header[0],
            ) from None
    check_never_backwards(table, times, table.header[0], "timecode")
    values = np.zeros((len(table.rows), len(schema)))
    values[:, targets] = numeric_columns(table, value_cols)
    head, eyes = pose_from_angles(values)
    return FrameBatch(
        time=times - times[0],
        weights=values,
        schema=schema,
        head_rotation=head,
        eyes=eyes,
        source={
            "format": "livelinkface-csv",
            "file": table.path,
            "start_timecode": table.rows[0][0].strip(),
            "timecode_fps": fps,
        },
    )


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


FORMATS = (
    Format(
        "livelinkface-csv",
        (".csv",),
        "Live Link Face take CSV (the iPhone app's take; export: the raw frames)",
        recognises=is_take_header,
        read_table=frames_from_table,
        write=write_llf_csv,
    ),
)
