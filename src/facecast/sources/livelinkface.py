"""Epic Live Link Face: the app's take CSV (specs/capture-protocols.md §6) and its angle channels.

The take CSV has ``Timecode``, a count column (``BlendShapeCount`` or ``BlendshapeCount``) and 61
value columns whose order differs from the UDP packet: columns are always mapped by header name,
case-insensitively. Frames come out in the ``livelinkface61`` schema (the 9 angle channels kept as
received) with ``head_rotation`` and ``eyes`` filled from the angles.

Angle conventions (undocumented by Epic; inferred, capture-protocols.md §11.5): the angles are
radians; the head quaternion is ``R_y(yaw) · R_x(pitch) · R_z(roll)`` in the tracker frame
(+y up, +z towards the camera); eye pitch and yaw are passed on as degrees unchanged in sign.
"""

from __future__ import annotations

import os
import re

import numpy as np

from facecast.channels import get_schema
from facecast.errors import InputFileError
from facecast.frames import FrameBatch
from facecast.quat import axis_angle, multiply
from facecast.sources.tabular import Table, check_row_lengths, numeric_columns, read_table

__all__ = [
    "frames_from_table",
    "is_take_header",
    "pose_from_angles",
    "read_take_csv",
    "timecode_seconds",
]

SCHEMA = "livelinkface61"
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


def pose_from_angles(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head quaternion and eye angles from ``livelinkface61`` rows.

    Parameters
    ----------
    values : (F, 61) float
        Rows in ``livelinkface61`` order (angles at columns 52–60, radians).

    Returns
    -------
    head_rotation : (F, 4) float64
        (w, x, y, z) = ``R_y(yaw) ⊗ R_x(pitch) ⊗ R_z(roll)``.
    eyes : (F, 4) float64
        Degrees: left pitch, left yaw, right pitch, right yaw.
    """
    s = get_schema(SCHEMA).index
    v = np.asarray(values, dtype=np.float64)
    head = multiply(
        multiply(axis_angle("y", v[:, s["HeadYaw"]]), axis_angle("x", v[:, s["HeadPitch"]])),
        axis_angle("z", v[:, s["HeadRoll"]]),
    )
    cols = [s["LeftEyePitch"], s["LeftEyeYaw"], s["RightEyePitch"], s["RightEyeYaw"]]
    return head, np.degrees(v[:, cols])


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
    bad = np.flatnonzero(np.diff(times) < 0)
    if bad.size:
        raise InputFileError(
            "timecode goes backwards",
            file=table.path,
            row=table.line_numbers[bad[0] + 1],
            column=table.header[0],
        )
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
            "start_timecode": table.rows[0][0],
        },
    )
