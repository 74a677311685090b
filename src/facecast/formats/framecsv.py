"""The generic frame CSV, read and written: ``time`` (seconds), optional ``tracked`` (0/1), then
channel columns.

Channel columns are named exactly as in one known schema (``facecast.channels``), in any order;
the schema is detected from the names and channels without a column read 0. Optional pose
columns, each group all or none: ``head_qw, head_qx, head_qy, head_qz`` (head quaternion),
``head_tx, head_ty, head_tz`` (head translation) and ``eye_left_pitch, eye_left_yaw,
eye_right_pitch, eye_right_yaw`` (degrees). For ``livelinkface61`` columns the head and eye angles
fill ``head_rotation`` and ``eyes`` unless pose columns are given.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.channels import detect_schema, get_schema, schema_ids
from facecast.csvtable import (
    Table,
    check_never_backwards,
    check_row_lengths,
    numeric_columns,
    read_table,
    write_csv_table,
)
from facecast.errors import InputFileError, SchemaError
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.sources.livelinkface import SCHEMA as LLF_SCHEMA
from facecast.sources.livelinkface import pose_from_angles

__all__ = ["FORMATS", "POSE_COLUMNS", "frames_from_table", "read_generic_csv", "write_frames_csv"]

#: Optional pose column groups: FrameBatch field → its columns, in order.
POSE_COLUMNS = {
    "head_rotation": ("head_qw", "head_qx", "head_qy", "head_qz"),
    "head_translation": ("head_tx", "head_ty", "head_tz"),
    "eyes": ("eye_left_pitch", "eye_left_yaw", "eye_right_pitch", "eye_right_yaw"),
}


def read_generic_csv(path: str | os.PathLike) -> FrameBatch:
    """Read a generic frame CSV (see module docstring).

    Raises
    ------
    InputFileError
        No ``time`` column, unknown columns, non-numeric or non-finite cells, ``tracked`` not
        0/1, time going backwards; each names file, row and column.
    """
    return frames_from_table(read_table(path))


def frames_from_table(table: Table) -> FrameBatch:
    """Frames from an already parsed generic CSV table."""
    table = check_row_lengths(table)
    low = [h.lower() for h in table.header]
    if "time" not in low:
        raise InputFileError(
            "no 'time' column (the first row must name the columns: time, [tracked,] channels)",
            file=table.path,
            row=1,
        )
    t_col = low.index("time")
    k_col = low.index("tracked") if "tracked" in low else None
    pose_cols: dict[str, list[int]] = {}
    for field, names in POSE_COLUMNS.items():
        present = [n for n in names if n in low]
        if present and len(present) != len(names):
            missing = next(n for n in names if n not in low)
            raise InputFileError(
                f"pose columns come as a group: {', '.join(names)}; {missing!r} is missing",
                file=table.path,
                row=1,
                column=present[0],
            )
        if present:
            pose_cols[field] = [low.index(n) for n in names]
    taken = {t_col, k_col, *(j for cols in pose_cols.values() for j in cols)}
    chan_cols = [j for j in range(len(table.header)) if j not in taken]
    names = [table.header[j] for j in chan_cols]
    try:
        schema = detect_schema(names)
    except SchemaError as e:
        known = {c for s in schema_ids() for c in get_schema(s).channels}
        unknown = next((n for n in names if n not in known), None)
        if unknown is None:  # every name is known, but they belong to different schemas
            raise InputFileError(
                f"channel columns mix schemas: {e}", file=table.path, row=1
            ) from None
        raise InputFileError(
            f"unknown channel column (channels must be named as in one of: "
            f"{', '.join(schema_ids())})",
            file=table.path,
            row=1,
            column=unknown,
        ) from None
    values = numeric_columns(table, [t_col, *([k_col] if k_col is not None else []), *chan_cols])
    time = values[:, 0]
    check_never_backwards(table, time, "time", "time")
    tracked = None
    first = 1
    if k_col is not None:
        flags = values[:, 1]
        wrong = np.flatnonzero((flags != 0) & (flags != 1))
        if wrong.size:
            i = int(wrong[0])
            raise InputFileError(
                f"tracked must be 0 or 1, got {table.rows[i][k_col].strip()!r}",
                file=table.path,
                row=table.line_numbers[i],
                column=table.header[k_col],
            )
        tracked = flags == 1
        first = 2
    weights = np.zeros((len(table.rows), len(schema)))
    weights[:, [schema.index[n] for n in names]] = values[:, first:]
    pose: dict[str, np.ndarray | None] = dict.fromkeys(POSE_COLUMNS)
    if schema.id == LLF_SCHEMA:
        pose["head_rotation"], pose["eyes"] = pose_from_angles(weights)
    for field, cols in pose_cols.items():
        pose[field] = numeric_columns(table, cols)
    return FrameBatch(
        time=time,
        weights=weights,
        schema=schema,
        tracked=tracked,
        **pose,
        source={"format": "generic-csv", "file": table.path},
    )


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


FORMATS = (
    Format(
        "generic-csv",
        (".csv",),
        "frame CSV: time, tracked, the channels of one schema, optional pose columns",
        recognises=lambda header: True,  # the fallback for any CSV no other format claims
        read_table=frames_from_table,
        writes="frames (record --csv, the demo's performance)",
    ),
)
