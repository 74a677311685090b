"""Numeric tables written as CSV atomically: nothing half-written is ever left at the path."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from facecast.errors import FacecastError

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
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            np.savetxt(
                fh, table, delimiter=",", fmt=list(fmt), header=",".join(columns), comments=""
            )
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise FacecastError(f"cannot write: {e.strerror or e}", file=str(path)) from e
    return path
