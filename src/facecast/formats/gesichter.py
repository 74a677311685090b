"""LLV ``.gesichter`` recordings (capture-protocols §6.1): the Live Link Face datagrams a
recorder kept, gzip-compressed (u8 version 6, u32 big-endian count, then u32-length-prefixed
datagrams). Read as frames (each datagram decoded by the Live Link Face codec) and written from
datagrams (the test recordings and the hostile corpus).
"""

from __future__ import annotations

import gzip
import os
import struct
import zlib
from pathlib import Path

from facecast.errors import DecodeError, InputFileError
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.sources.frame import frames_to_batch
from facecast.sources.livelinkface import VERSION, LiveLinkFaceDecoder
from facecast.textfiles import write_atomic

__all__ = ["FORMATS", "MAX_RECORDING", "read_frames", "read_gesichter", "write_gesichter"]

MAX_RECORDING = 1 << 30  # bytes of a .gesichter once unpacked


def read_gesichter(path: str | os.PathLike) -> list[bytes]:
    """The datagrams of an LLV ``.gesichter`` recording (gzip; u8 version, u32 BE count, then
    length-prefixed datagrams).

    Raises
    ------
    InputFileError
        Not gzip, wrong version, truncated records or trailing bytes.
    """
    shown = os.fspath(path)
    try:
        with gzip.open(path, "rb") as f:
            raw = f.read(MAX_RECORDING + 1)  # a gzip bomb is read no further than this
    except FileNotFoundError:
        raise InputFileError("no such file", file=shown) from None
    except (OSError, EOFError, zlib.error) as e:
        raise InputFileError(f"not a gzip .gesichter recording: {e}", file=shown) from e
    if len(raw) > MAX_RECORDING:
        raise InputFileError(f"more than {MAX_RECORDING} bytes once unpacked", file=shown)
    if len(raw) < 5 or raw[0] != VERSION:
        raise InputFileError("not a version-6 .gesichter recording", file=shown)
    (count,) = struct.unpack_from(">I", raw, 1)
    pos, out = 5, []
    for i in range(count):
        if len(raw) - pos < 4:
            raise InputFileError(f"record {i + 1} of {count} is truncated", file=shown)
        (n,) = struct.unpack_from(">I", raw, pos)
        if len(raw) - pos - 4 < n:
            raise InputFileError(f"record {i + 1} of {count} is truncated", file=shown)
        out.append(raw[pos + 4 : pos + 4 + n])
        pos += 4 + n
    if pos != len(raw):
        raise InputFileError(f"{len(raw) - pos} bytes after the last record", file=shown)
    return out


def write_gesichter(path: str | os.PathLike, packets: list[bytes]) -> Path:
    """Write datagrams as an LLV ``.gesichter`` recording."""
    body = b"".join(struct.pack(">I", len(p)) + p for p in packets)
    header = bytes([VERSION]) + struct.pack(">I", len(packets))
    return write_atomic(path, gzip.compress(header + body))


def read_frames(path: str | os.PathLike) -> FrameBatch:
    """The frames of a recording, in time order, time from the first (datagrams may arrive out
    of order); a damaged datagram is an error naming its record."""
    decoder, frames = LiveLinkFaceDecoder(), []
    for i, packet in enumerate(read_gesichter(path)):
        try:
            frames += decoder.frames(packet)
        except DecodeError as e:
            raise InputFileError(f"record {i + 1}: {e}", file=os.fspath(path)) from e
    if not frames:
        raise InputFileError("no frames", file=os.fspath(path))
    batch = frames_to_batch(frames)
    order = batch.time.argsort(kind="stable")  # datagrams may arrive out of order
    batch = batch.select(order)
    return FrameBatch(
        time=batch.time - batch.time[0],
        weights=batch.weights,
        schema=batch.schema,
        head_rotation=batch.head_rotation,
        eyes=batch.eyes,
        source={"format": "llv-gesichter", "file": os.fspath(path)},
    )


FORMATS = (
    Format(
        "llv-gesichter",
        (".gesichter",),
        "LLV recording of Live Link Face datagrams (gzip)",
        read=read_frames,
        writes="datagrams (write_gesichter)",
    ),
)
