"""FaceShift ``.fsb`` clips (capture-protocols §2): the TCP stream stored verbatim, a blendshape
names message then one tracking state per frame. Read as frames; a take's raw frames are written
the same way (``faceshift51`` names, converted through the schema tables when the take has
another schema), so FaceShift-era tools read facecast takes.
"""

from __future__ import annotations

import os
from pathlib import Path

from facecast.channels import get_schema
from facecast.errors import DecodeError, FacecastError, InputFileError
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.sources import faceshift
from facecast.sources.encode import encode_frames
from facecast.sources.frame import frames_to_batch
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["FORMATS", "read_fsb", "write_fsb"]


def read_fsb(path: str | os.PathLike) -> FrameBatch:
    """Read a ``.fsb`` clip (the TCP stream stored verbatim: names, then tracking states).

    Raises
    ------
    InputFileError
        Missing file, a desynchronised stream, a bad message (with its byte offset), or no frames.
    """
    shown = os.fspath(path)
    p = Path(path)
    if not p.is_file():
        raise InputFileError("no such file", file=shown)
    stream, decoder, frames = faceshift.MessageStream(), faceshift.FaceShiftDecoder(), []
    try:
        items = stream.feed(p.read_bytes())
    except DecodeError as e:
        raise InputFileError(f"not a FaceShift stream: {e}", file=shown) from e
    for i, item in enumerate(items):
        if isinstance(item, DecodeError):
            raise InputFileError(f"message {i + 1}: {item}", file=shown)
        try:
            frames += decoder.frames(item)
        except DecodeError as e:
            raise InputFileError(f"message {i + 1}: {e}", file=shown) from e
    if stream.buffered:
        raise InputFileError(f"ends inside a message ({stream.buffered} bytes left)", file=shown)
    if not frames:
        raise InputFileError("no tracking frames", file=shown)
    if len({f.schema for f in frames}) > 1:
        raise InputFileError("the channel set changes inside the clip", file=shown)
    batch = frames_to_batch(frames)
    t0 = batch.time[0]
    return FrameBatch(
        time=batch.time - t0,
        weights=batch.weights,
        schema=batch.schema,
        tracked=batch.tracked,
        head_rotation=batch.head_rotation,
        head_translation=batch.head_translation,
        eyes=batch.eyes,
        source={"format": "faceshift-fsb", "file": shown},
    )


def write_fsb(take: Take, path: str | os.PathLike) -> Path:
    """Write the take's raw frames as a ``.fsb`` clip (atomically)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    names = faceshift.encode_names(get_schema("faceshift51").channels)
    return write_atomic(path, names + b"".join(encode_frames(take.frames, "faceshift")))


FORMATS = (
    Format(
        "faceshift-fsb",
        (".fsb",),
        "FaceShift clip: the binary stream as recorded (names, then tracking states)",
        read=read_fsb,
        write=write_fsb,
    ),
)
