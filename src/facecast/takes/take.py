"""The Take model and its single-file format ``.fctake``.

A ``.fctake`` is a zip archive (no pickle anywhere) holding ``take.json`` (format, version,
schema, metadata, the list of arrays) and one ``.npy`` file per array under ``raw/``:
``time``, ``tracked``, ``weights``, ``head_rotation``, ``head_translation``, ``eyes``,
``source_time`` (the tracker's own clock, seconds) and ``receive_time`` (the local clock at
receipt, seconds since the epoch). Later parts of the pipeline add baked curves under ``curves/``.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from facecast.archive import open_archive, read_json_member, read_npy
from facecast.channels import get_schema
from facecast.errors import FacecastError, TakeError
from facecast.frames import FrameBatch
from facecast.models import validate
from facecast.takes.curveset import CURVE_ARRAYS, CurveSet
from facecast.takes.layers import LayersMeta
from facecast.textfiles import json_type, write_atomic

__all__ = ["FORMAT", "Take", "load_take"]

FORMAT = "facecast.take"
VERSION = 1
_RAW = ("time", "tracked", "weights", "head_rotation", "head_translation", "eyes")


@dataclass(frozen=True, eq=False)
class Take:
    """One performance.

    Attributes
    ----------
    frames : FrameBatch
        Every frame as received, in source-time order; ``time`` starts at 0.
    source_time : (F,) float64
        The tracker's clock in seconds (receive time where the protocol has none).
    receive_time : (F,) float64
        Local wall-clock time of receipt, seconds since the epoch.
    meta : dict
        Performer, source (protocol, port, sender), notes, counts of errors and drops, ...
    """

    frames: FrameBatch
    source_time: np.ndarray
    receive_time: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    curves: CurveSet | None = None

    def __post_init__(self) -> None:
        n = len(self.frames)
        for name in ("source_time", "receive_time"):
            try:
                arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            except (TypeError, ValueError):
                raise TakeError(f"{name} is not numbers") from None
            if arr.shape != (n,):
                raise TakeError(f"{name} must have shape ({n},), got {arr.shape}")
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.frames)

    @staticmethod
    def from_frames(
        frames: FrameBatch,
        receive_time: np.ndarray | None = None,
        meta: dict[str, Any] | None = None,
    ) -> Take:
        """A take of frames whose ``time`` is the source clock (it is kept as ``source_time``)."""
        n = len(frames)
        recv = np.zeros(n) if receive_time is None else receive_time
        return Take(frames, frames.time.copy(), recv, dict(meta or {}))

    @property
    def timecode(self) -> dict[str, Any] | None:
        """``{"start": "HH:MM:SS:FF[.fff]", "fps": rate}``: the timecode of the take's first
        frame as its source gave it (a Live Link Face take CSV), or None. Every export that has a
        place for it keeps it."""
        start = self.frames.source.get("start_timecode")
        if not start:
            return None
        return {"start": str(start), "fps": float(self.frames.source.get("timecode_fps") or 60.0)}

    def with_curves(self, curves: CurveSet | None) -> Take:
        """The same take with other rig curves (the raw frames are never touched)."""
        return Take(self.frames, self.source_time, self.receive_time, dict(self.meta), curves)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the ``.fctake`` file atomically (a temporary file renamed into place)."""
        return write_atomic(path, self.to_bytes(), TakeError)

    @classmethod
    def from_bytes(cls, data: bytes, name: str = "(take bytes)") -> Take:
        """Read a take from the bytes of a ``.fctake`` file; ``name`` is shown in errors."""
        return _load_zip(io.BytesIO(data), name)

    def to_bytes(self) -> bytes:
        """The bytes of this take's ``.fctake`` file."""
        f = self.frames
        arrays = {name: getattr(f, name) for name in _RAW}
        arrays["source_time"] = self.source_time
        arrays["receive_time"] = self.receive_time
        header = {
            "format": FORMAT,
            "version": VERSION,
            "schema": f.schema.id,
            "channels": list(f.channels),
            "frames": len(f),
            "source": f.source,
            "meta": self.meta,
            "arrays": {k: f"raw/{k}.npy" for k in arrays},
        }
        if self.curves is not None:
            c = self.curves
            header["curves"] = {
                "fps": c.fps,
                "channels": list(c.channels),
                "meta": c.meta,
                "arrays": {k: f"curves/{k}.npy" for k in CURVE_ARRAYS},
            }
            arrays.update({f"curves/{k}": v for k, v in c.arrays().items()})
        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
            z.writestr("take.json", json.dumps(header, indent=1, default=str))
            for name, arr in arrays.items():
                buf = io.BytesIO()
                np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
                member = f"{name}.npy" if name.startswith("curves/") else f"raw/{name}.npy"
                z.writestr(member, buf.getvalue())
        return out.getvalue()


def _header(z: zipfile.ZipFile, shown: str) -> dict:
    """``take.json``, its fields checked for type before anything is built from them."""
    h = read_json_member(z, "take.json", shown, TakeError)
    if h.get("format") != FORMAT or h.get("version") != VERSION:
        raise TakeError(f"not a version-{VERSION} take", file=shown, column="format")
    json_type(h.get("schema"), str, shown, "schema", TakeError)
    for key in ("source", "meta"):
        json_type(h.setdefault(key, {}), dict, shown, key, TakeError)
    _member_map(h.get("arrays"), (*_RAW, "source_time", "receive_time"), shown, "arrays")
    if "curves" in h:
        c = json_type(h["curves"], dict, shown, "curves", TakeError)
        json_type(c.get("fps"), (int, float), shown, "curves.fps", TakeError)
        channels = json_type(c.get("channels"), list, shown, "curves.channels", TakeError)
        if not all(isinstance(n, str) for n in channels):
            raise TakeError("curve channels are not names", file=shown, column="curves.channels")
        json_type(c.setdefault("meta", {}), dict, shown, "curves.meta", TakeError)
        validate(LayersMeta, c["meta"], shown, TakeError, prefix="curves.meta")
        _member_map(c.get("arrays"), CURVE_ARRAYS, shown, "curves.arrays")
    return h


def _member_map(value: Any, needed: tuple[str, ...], shown: str, field: str) -> dict:
    m = json_type(value, dict, shown, field, TakeError)
    missing = [k for k in needed if not isinstance(m.get(k), str)]
    if missing:
        raise TakeError(f"no member named for {', '.join(missing)}", file=shown, column=field)
    return m


def _load_zip(source: Path | io.BytesIO, shown: str) -> Take:
    with open_archive(source, shown, TakeError, "take file") as z:
        header = _header(z, shown)
        arrays = {k: read_npy(z, m, shown, TakeError) for k, m in header["arrays"].items()
                  if k in (*_RAW, "source_time", "receive_time")}  # fmt: skip
        curves = None
        if "curves" in header:
            ch = header["curves"]
            ca = {k: read_npy(z, ch["arrays"][k], shown, TakeError) for k in CURVE_ARRAYS}
            try:
                curves = CurveSet(ch["fps"], tuple(ch["channels"]), meta=ch["meta"], **ca)
            except TakeError as e:
                raise TakeError(f"inconsistent curves: {e.message}", file=shown) from e
    schema = get_schema(header["schema"])
    if list(schema.channels) != header.get("channels", list(schema.channels)):
        raise TakeError("channel list differs from its schema", file=shown, column="channels")
    try:
        frames = FrameBatch(**{k: arrays[k] for k in _RAW}, schema=schema, source=header["source"])
        return Take(frames, arrays["source_time"], arrays["receive_time"], header["meta"], curves)
    except FacecastError as e:
        raise TakeError(f"inconsistent take: {e}", file=shown) from e


def load_take(path: str | os.PathLike) -> Take:
    """Open a ``.fctake`` file, or the journal of a recording that did not finish.

    Raises
    ------
    TakeError
        Missing, unreadable or inconsistent file.
    """
    path = Path(path)
    if not path.exists():
        raise TakeError("no such take", file=str(path))
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic == b"PK\x03\x04":
        return _load_zip(path, str(path))
    from facecast.takes.journal import JOURNAL_MAGIC, read_journal

    if magic == JOURNAL_MAGIC:
        return read_journal(path)
    raise TakeError(
        "not a take file (.fctake) nor a recording journal (a frame file becomes a take with "
        "facecast take import, or facecast bake)",
        file=str(path),
    )
