"""File formats: one module per format, each holding its reader, its writer and its registry
entry (:class:`~facecast.formats.base.Format`).

:data:`FORMATS` is the registry; :func:`read_frames` picks the reader by file ending or, for a
CSV, by its header row; :func:`export_take` picks the writer by file ending. The CLI's help, the
docs' table (``docs/formats.md``) and :data:`EXPORTERS` are generated from it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from facecast.checks import positive
from facecast.csvtable import read_table
from facecast.errors import FacecastError, InputFileError
from facecast.formats import (
    bvh,
    fctake,
    framecsv,
    fsb,
    gesichter,
    gltf,
    interchange,
    jsonfile,
    llfcsv,
    rawcsv,
    rigcsv,
)
from facecast.formats.base import Format
from facecast.frames import FrameBatch
from facecast.takes import Take, load_take

__all__ = [
    "EXPORTERS",
    "FORMATS",
    "TAKE_SUFFIXES",
    "Format",
    "export_take",
    "format_table",
    "import_take",
    "read_frames",
    "take_output",
]

#: every format, by name; CSV readers are tried in this order (the generic CSV last)
FORMATS: dict[str, Format] = {
    f.name: f
    for module in (fctake, fsb, gesichter, llfcsv, framecsv, rawcsv, rigcsv, gltf, bvh, jsonfile)
    for f in module.FORMATS
} | {f.name: f for f in interchange.FORMATS}

#: file ending → reader, for formats recognised by their name
_BY_SUFFIX: dict[str, Callable] = {
    s: f.read for f in FORMATS.values() if f.read is not None for s in f.suffixes
}

#: endings of facecast's own takes (a take and its journal): imported as they are
TAKE_SUFFIXES = fctake.FORMATS[0].suffixes + fctake.FORMATS[1].suffixes

#: file ending → (description, take writer): what ``facecast export`` writes
EXPORTERS: dict[str, tuple[str, Callable]] = {
    s: (f.description, f.write) for f in FORMATS.values() if f.write is not None for s in f.suffixes
}


def read_frames(path: str | os.PathLike, fps: float | None = None) -> FrameBatch:
    """Read any supported frame file: a take (``.fctake``, or the ``.journal`` of an interrupted
    recording), a FaceShift ``.fsb`` clip, an LLV ``.gesichter`` recording, a Live Link Face take
    CSV (its timecode at ``fps``, default 60) or a generic frame CSV.

    Raises
    ------
    InputFileError
        The file is missing, empty or malformed; the message names file, row and column.
    """
    reader = _BY_SUFFIX.get(Path(path).suffix.lower())
    if reader is not None:
        return reader(path)
    table = read_table(path)
    for f in FORMATS.values():
        if f.recognises is not None and f.recognises(table.header):
            if f.name == "livelinkface-csv" and fps is not None:
                return f.read_table(table, positive(fps, "--fps", InputFileError))
            return f.read_table(table)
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
    if Path(path).suffix.lower() in TAKE_SUFFIXES:
        return load_take(path)
    batch = read_frames(path, fps)
    meta = {"imported_from": {"file": Path(path).name, "format": batch.source.get("format")}}
    return Take.from_frames(batch, meta=meta)


def export_take(take: Take, path: str | os.PathLike) -> Path:
    """Write a take in the format its file ending names."""
    suffix = Path(path).suffix.lower()
    if suffix not in EXPORTERS:
        raise FacecastError(
            f"unknown export format {suffix!r} (formats: {', '.join(EXPORTERS)})",
            file=os.fspath(path),
        )
    return EXPORTERS[suffix][1](take, path)


def format_table() -> str:
    """The Markdown table of every format (docs/formats.md holds it; a test keeps them equal)."""
    rows = ["| format | endings | read | written | what |", "|---|---|---|---|---|"]
    for f in FORMATS.values():
        ends = " ".join(f.suffixes)
        rows.append(f"| `{f.name}` | {ends} | {f.read_by or '—'} | {f.written_by or '—'} "
                    f"| {f.description} |")  # fmt: skip
    return "\n".join(rows)
