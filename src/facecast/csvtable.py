"""Comma-separated tables, read and written: the header, rows and numeric cells every CSV format
(frame files, rig channels, survey tables) shares.

Every read error names the file, the 1-based row and the column, so a user can find the cell;
a write goes through a temporary file renamed into place, so nothing half-written is left.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.errors import InputFileError
from facecast.textfiles import csv_rows, read_text, replacing

__all__ = [
    "Table",
    "check_never_backwards",
    "check_row_lengths",
    "numeric_columns",
    "read_table",
    "write_csv_table",
]


@dataclass(frozen=True)
class Table:
    """A parsed CSV file: header cells, data rows (cells as text) and their line numbers."""

    path: str
    header: list[str]
    rows: list[list[str]]
    line_numbers: list[int]


def read_table(path: str | os.PathLike) -> Table:
    """Read a CSV file (UTF-8, optional BOM) into text cells; blank lines are skipped.

    Row lengths are not checked here: each format does that with :func:`check_row_lengths`.
    """
    shown = os.fspath(path)
    text = read_text(path)
    found = csv_rows(text, shown)
    if not found:
        raise InputFileError("empty file (no header row)", file=shown)
    header = [c.strip() for c in found[0][1]]
    rows = [cells for _, cells in found[1:]]
    lines = [line for line, _ in found[1:]]
    seen: set[str] = set()
    for name in header:
        key = name.lower()
        if not name:
            raise InputFileError("a header cell is empty", file=shown, row=1)
        if key in seen:
            raise InputFileError("column appears twice", file=shown, row=1, column=name)
        seen.add(key)
    if not rows:
        raise InputFileError("no data rows after the header", file=shown, row=1)
    return Table(shown, header, rows, lines)


def check_row_lengths(table: Table, *, skip_short: bool = False) -> Table:
    """Require every row to have as many cells as the header.

    With ``skip_short``, rows with fewer cells are dropped (a take's truncated last line) and
    only longer rows are an error.
    """
    n = len(table.header)
    keep = []
    for i, row in enumerate(table.rows):
        if len(row) == n:
            keep.append(i)
        elif not (skip_short and len(row) < n):
            raise InputFileError(
                f"has {len(row)} cells, the header has {n}",
                file=table.path,
                row=table.line_numbers[i],
            )
    if len(keep) == len(table.rows):
        return table
    if not keep:
        raise InputFileError("no complete data rows", file=table.path, row=1)
    return Table(
        table.path,
        table.header,
        [table.rows[i] for i in keep],
        [table.line_numbers[i] for i in keep],
    )


def numeric_columns(table: Table, columns: list[int]) -> np.ndarray:
    """Parse the given columns of every row as finite float64.

    Returns
    -------
    (N, len(columns)) float64

    Raises
    ------
    InputFileError
        Naming the row and column of the first cell that is not a finite number.
    """
    cells = np.array([[r[c] for c in columns] for r in table.rows], dtype=object).reshape(
        len(table.rows), len(columns)
    )
    try:
        values = cells.astype(np.float64)
    except ValueError:
        for i, row in enumerate(cells):
            for j, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    raise InputFileError(
                        f"{cell.strip()!r} is not a number" if cell.strip() else "empty cell",
                        file=table.path,
                        row=table.line_numbers[i],
                        column=table.header[columns[j]],
                    ) from None
        raise  # unreachable: some cell failed above
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise InputFileError(
            f"{table.rows[i][columns[j]].strip()!r} is not a finite number",
            file=table.path,
            row=table.line_numbers[i],
            column=table.header[columns[j]],
        )
    return values


def check_never_backwards(table: Table, times: np.ndarray, column: str, what: str) -> None:
    """``times`` (one per data row) never decrease, else an error naming the first row where
    ``what`` goes backwards."""
    bad = np.flatnonzero(np.diff(times) < 0)
    if bad.size:
        raise InputFileError(f"{what} goes backwards", file=table.path,
                             row=table.line_numbers[bad[0] + 1], column=column)  # fmt: skip


def write_csv_table(
    path: str | os.PathLike, columns: Sequence[str], table: np.ndarray, fmt: Sequence[str]
) -> Path:
    """Write a header row and ``table`` to ``path`` through a temporary file renamed into place.

    Parameters
    ----------
    path : path
        Destination; its folder must exist.
    columns : sequence of str
        Header cells, one per column of ``table``.
    table : (N, len(columns)) float64
    fmt : sequence of str
        printf-style format per column.

    Raises
    ------
    FacecastError
        The folder does not exist or cannot be written; the destination is left untouched.
    """
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        np.savetxt(fh, table, delimiter=",", fmt=list(fmt), header=",".join(columns), comments="")
    return Path(path)
