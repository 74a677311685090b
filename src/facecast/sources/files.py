"""Frame files by content: a registry of readers keyed by what the header row shows."""

from __future__ import annotations

import os
from collections.abc import Callable

from facecast.frames import FrameBatch
from facecast.sources import genericcsv, livelinkface
from facecast.sources.tabular import Table, read_table

__all__ = ["FILE_READERS", "read_frames"]

#: (format name, recognises the header row, frames from the parsed table); first match wins.
FILE_READERS: tuple[tuple[str, Callable[[list[str]], bool], Callable[[Table], FrameBatch]], ...] = (
    ("livelinkface-csv", livelinkface.is_take_header, livelinkface.frames_from_table),
    ("generic-csv", lambda header: True, genericcsv.frames_from_table),
)


def read_frames(path: str | os.PathLike) -> FrameBatch:
    """Read any supported frame file (Live Link Face take CSV or generic frame CSV).

    Raises
    ------
    InputFileError
        The file is missing, empty or malformed; the message names file, row and column.
    """
    table = read_table(path)
    for _name, recognises, reader in FILE_READERS:
        if recognises(table.header):
            return reader(table)
    raise AssertionError("the generic reader accepts every header")
