"""Frame files: readers chosen by file ending (binary formats) or by the header row (CSVs)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from facecast.checks import positive
from facecast.errors import DecodeError, FacecastError, InputFileError
from facecast.frames import FrameBatch
from facecast.sources import faceshift, genericcsv, livelinkface
from facecast.sources.frame import frames_to_batch
from facecast.sources.tabular import Table, read_table
from facecast.takes import Take

__all__ = ["FILE_READERS", "FILE_SUFFIXES", "import_take", "read_frames", "take_output"]


def _read_take(path: str | os.PathLike) -> FrameBatch:
    from facecast.takes import load_take

    try:
        return load_take(path).frames
    except FacecastError as e:
        raise InputFileError(e.message, file=os.fspath(path)) from e


def _read_gesichter(path: str | os.PathLike) -> FrameBatch:
    decoder, frames = livelinkface.LiveLinkFaceDecoder(), []
    for i, packet in enumerate(livelinkface.read_gesichter(path)):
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


#: file ending → reader, for formats recognised by their name
FILE_SUFFIXES: dict[str, Callable[[str | os.PathLike], FrameBatch]] = {
    ".fsb": faceshift.read_fsb,
    ".fctake": _read_take,
    ".journal": _read_take,
    ".gesichter": _read_gesichter,
}

#: (format name, recognises the header row, frames from the parsed table); first match wins.
FILE_READERS: tuple[tuple[str, Callable[[list[str]], bool], Callable[[Table], FrameBatch]], ...] = (
    ("livelinkface-csv", livelinkface.is_take_header, livelinkface.frames_from_table),
    ("generic-csv", lambda header: True, genericcsv.frames_from_table),
)


def read_frames(path: str | os.PathLike, fps: float | None = None) -> FrameBatch:
    """Read any supported frame file: a take (``.fctake``, or the ``.journal`` of an interrupted
    recording), a FaceShift ``.fsb`` clip, an LLV ``.gesichter`` recording, a Live Link Face take
    CSV (its timecode at ``fps``, default 60) or a generic frame CSV.

    Raises
    ------
    InputFileError
        The file is missing, empty or malformed; the message names file, row and column.
    """
    reader = FILE_SUFFIXES.get(Path(path).suffix.lower())
    if reader is not None:
        return reader(path)
    table = read_table(path)
    for name, recognises, parse in FILE_READERS:
        if recognises(table.header):
            if name == "livelinkface-csv" and fps is not None:
                return parse(table, positive(fps, "--fps", InputFileError))
            return parse(table)
    raise AssertionError("the generic reader accepts every header")


def take_output(path: str | os.PathLike) -> Path:
    """Where a command that writes in place puts the take made from ``path``: the take itself,
    the take an interrupted recording's journal belonged to, or ``FILE.fctake`` beside any other
    file (never over an existing file)."""
    p = Path(path)
    if p.suffix.lower() == ".fctake":
        return p
    out = p.with_suffix("") if p.suffix.lower() == ".journal" else p
    out = out if out.suffix.lower() == ".fctake" else out.with_suffix(".fctake")
    if out.exists():
        raise FacecastError(f"{out} exists: give -o to write elsewhere", file=os.fspath(p))
    return out


def import_take(path: str | os.PathLike, fps: float | None = None) -> Take:
    """Any frame file as a take: a take or journal as it is, any other file's frames (see
    :func:`read_frames`) with where they came from in ``meta["imported_from"]``; a Live Link
    Face take CSV keeps its start timecode (``frames.source["start_timecode"]``)."""
    if Path(path).suffix.lower() in (".fctake", ".journal"):
        from facecast.takes import load_take

        return load_take(path)
    batch = read_frames(path, fps)
    meta = {"imported_from": {"file": Path(path).name, "format": batch.source.get("format")}}
    return Take.from_frames(batch, meta=meta)
