"""What a file format module registers: :class:`Format`."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from facecast.csvtable import Table
    from facecast.frames import FrameBatch
    from facecast.takes import Take

__all__ = ["Format"]

PathLike = str | os.PathLike


@dataclass(frozen=True)
class Format:
    """One file format: its name, file endings, what it is, and how facecast reads and writes it.

    ``read`` gives the frames of a file chosen by its ending; ``read_table`` gives them from an
    already parsed CSV whose header row ``recognises`` accepts (CSV formats share ``.csv``, so
    the header picks the reader, first match in registry order). ``write`` writes a take (the
    ``export`` command and :func:`facecast.formats.export_take`); a format written only from
    other data (rig channels, a frame batch) names that function in ``writes`` for the docs.
    """

    name: str
    suffixes: tuple[str, ...]
    description: str
    read: Callable[[PathLike], FrameBatch] | None = None
    recognises: Callable[[list[str]], bool] | None = None
    read_table: Callable[[Table], FrameBatch] | None = None
    write: Callable[[Take, PathLike], Path] | None = None
    writes: str = ""  # what writes it when ``write`` is not a take writer: "rig channels", ...

    @property
    def read_by(self) -> str:
        """How a file of this format is recognised: "by ending", "by header row" or ""."""
        return "by ending" if self.read else ("by header row" if self.read_table else "")

    @property
    def written_by(self) -> str:
        """What writes it: "export" (a take writer) or the ``writes`` note."""
        return "export" if self.write else self.writes
