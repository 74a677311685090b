"""facecast's own take files as frame sources: a ``.fctake`` (the take model and its file live in
:mod:`facecast.takes`) or the ``.journal`` an interrupted recording left, read back whole."""

from __future__ import annotations

import os

from facecast.errors import FacecastError, InputFileError
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.takes import load_take

__all__ = ["FORMATS", "read_frames"]


def read_frames(path: str | os.PathLike) -> FrameBatch:
    """The raw frames of a take or a recording's journal."""
    try:
        return load_take(path).frames
    except FacecastError as e:
        raise InputFileError(e.message, file=os.fspath(path)) from e


FORMATS = (
    Format(
        "fctake",
        (".fctake",),
        "facecast take: raw frames, rig curves, layers, history (zip of .npy and JSON)",
        read=read_frames,
        writes="every take command (record, bake, simplify, edit)",
    ),
    Format(
        "journal",
        (".journal",),
        "a recording's journal (crash-safe, flushed every second); read as the take it becomes",
        read=read_frames,
        writes="record, while recording",
    ),
)
