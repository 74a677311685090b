"""Numeric tables written as CSV atomically: nothing half-written is ever left at the path."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from facecast.textfiles import replacing

__all__ = ["write_csv_table"]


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
