"""One exception hierarchy for facecast (CONVENTIONS rule 7).

Every error the user can cause derives from :class:`FacecastError`. An error may carry the file,
the (1-based) row and the column or field it concerns; ``str(error)`` renders them as one line,
which the CLI prints as is.
"""

from __future__ import annotations

import os


class FacecastError(Exception):
    """Base of every facecast error.

    Parameters
    ----------
    message : str
        What is wrong, in words a user understands.
    file : str or os.PathLike, optional
        The file concerned.
    row : int, optional
        1-based line number in that file.
    column : str, optional
        Column or field name.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | os.PathLike | None = None,
        row: int | None = None,
        column: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = os.fspath(file) if file is not None else None
        self.row = row
        self.column = column

    def __str__(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.row is not None:
            where.append(f"row {self.row}")
        if self.column is not None:
            where.append(f"column {self.column!r}")
        return f"{', '.join(where)}: {self.message}" if where else self.message


class SchemaError(FacecastError):
    """Unknown channel schema, unknown channel names, or no conversion between two schemas."""


class FrameError(FacecastError):
    """A FrameBatch built from arrays of the wrong shape, dtype or with non-finite values."""


class InputFileError(FacecastError):
    """A frame or take file that cannot be read (missing, empty, malformed cells)."""


class DataFileError(FacecastError):
    """A facecast data file (rig, mapping, schema table) that fails validation."""


class RigError(DataFileError):
    """A rig definition that is inconsistent (unknown axes, bad limits, duplicate names)."""


class MappingError(DataFileError):
    """A mapping that is inconsistent or does not fit its rig or source schema."""


class DecodeError(FacecastError):
    """A packet or message that cannot be decoded; receivers count it and go on."""


class StreamOutOfStep(DecodeError):
    """A byte stream (TCP) lost its framing; the connection must be dropped and reopened.

    ``messages`` (from the reassembler) or ``frames`` (from a decoder) hold what was decoded
    before the bad header, so a resync loses no whole message."""

    def __init__(self, message: str, *, messages: list | None = None, **where) -> None:
        super().__init__(message, **where)
        self.messages = messages or []
        self.frames: list = []


class TakeError(FacecastError):
    """A take file that cannot be read or written."""


class EvaluationError(FacecastError):
    """A study's responses that do not fit its design, or an analysis option that does not
    exist."""


class EnvironmentMissing(FacecastError):
    """Something the machine lacks for the asked-for work (an optional package, a program)."""
