"""One contingency table as a CSV file: numbers only, or with the paper's row and level labels.

Accepted layouts (comma-separated): an R × L block of numbers; or the same with a header row
(``,0,1,2,3,4,5``) and/or a first column of row labels (``Hap``, ``Ang``, …).
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

import numpy as np

from facecast.errors import InputFileError
from facecast.textfiles import csv_rows, read_text, write_atomic

__all__ = ["read_table_csv", "write_table_csv"]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def read_table_csv(path: str | os.PathLike) -> np.ndarray:
    """Read one table.

    Returns
    -------
    (R, L) float64, non-negative and finite

    Raises
    ------
    InputFileError
        Naming the row and column of a bad cell, or a ragged or empty table.
    """
    shown = os.fspath(path)
    text = read_text(path)
    rows = [(line, [c.strip() for c in r]) for line, r in csv_rows(text, shown)]
    if not rows:
        raise InputFileError("empty file", file=shown)
    first_line, first = rows[0]
    if not first[0] or not all(_is_number(c) for c in first[1:]):
        rows = rows[1:]  # a header row of level labels (empty corner cell, or text labels)
    if not rows:
        raise InputFileError("no table rows after the header", file=shown, row=first_line)
    labelled = not _is_number(rows[0][1][0]) if rows[0][1] else False
    values = []
    width = None
    for line, cells in rows:
        cells = cells[1:] if labelled else cells
        if width is None:
            width = len(cells)
        if len(cells) != width:
            raise InputFileError(
                f"has {len(cells)} values, the first row {width}", file=shown, row=line
            )
        row = []
        for j, cell in enumerate(cells):
            col = str(j + 1 + labelled)
            try:
                v = float(cell)
            except ValueError:
                raise InputFileError(
                    f"{cell!r} is not a number", file=shown, row=line, column=col
                ) from None
            if not math.isfinite(v) or v < 0:
                raise InputFileError(
                    f"{cell!r} is not a finite non-negative count", file=shown, row=line, column=col
                )
            row.append(v)
        values.append(row)
    return np.array(values, dtype=np.float64)


def write_table_csv(
    table: np.ndarray, path: str | os.PathLike, rows: list[str], levels: list[int]
) -> Path:
    """Write one table with row and level labels."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["", *levels])
    for label, values in zip(rows, table, strict=True):
        w.writerow([label, *(f"{v:.6g}" for v in values)])
    return write_atomic(path, out.getvalue())


#: the header of the long tables file ``eval report`` writes (``report_tables.csv``)
LONG_HEADER = ["type", "intended", "rated", "level", "count", "normalised"]


def is_long_tables(path: str | os.PathLike) -> bool:
    """Whether ``path`` starts with the header of a ``report_tables.csv``."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            first = fh.readline()
    except OSError:
        return False
    return [c.strip() for c in first.split(",")] == LONG_HEADER


def read_long_tables(path: str | os.PathLike, kind: str) -> dict[str, np.ndarray]:
    """``{intended emotion: (rated emotions, levels) normalised table}`` of video type ``kind``
    from a ``report_tables.csv``; rows and columns in the order the file lists them.

    Raises
    ------
    InputFileError
        A row that is not six fields, a value that is not a finite non-negative number, or no
        row of type ``kind`` (the types the file has are named).
    """
    shown = os.fspath(path)
    cells: dict[str, dict[tuple[str, str], float]] = {}
    rated_order: dict[str, None] = {}
    level_order: dict[str, None] = {}
    kinds: dict[str, None] = {}
    for line, row in list(csv_rows(read_text(path), shown))[1:]:
        if len(row) != len(LONG_HEADER):
            raise InputFileError(f"has {len(row)} fields, not 6", file=shown, row=line)
        t, intended, rated, level, _count, norm = (c.strip() for c in row)
        kinds[t] = None
        if t != kind:
            continue
        try:
            v = float(norm)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v >= 0):
            raise InputFileError(f"{norm!r} is not a number >= 0", file=shown, row=line,
                                 column="normalised")  # fmt: skip
        rated_order[rated] = None
        level_order[level] = None
        cells.setdefault(intended, {})[(rated, level)] = v
    if not cells:
        raise InputFileError(f"no rows of type {kind!r} (types: {', '.join(kinds)})", file=shown)
    return {e: np.array([[c.get((r, lv), 0.0) for lv in level_order] for r in rated_order])
            for e, c in cells.items()}  # fmt: skip
