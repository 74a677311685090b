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

from facecast.channels import get_schema
from facecast.errors import FacecastError, TakeError
from facecast.frames import FrameBatch
from facecast.takes.curveset import CURVE_ARRAYS, CurveSet
from facecast.textfiles import write_atomic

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
            arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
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


def _load_zip(source: Path | io.BytesIO, shown: str) -> Take:
    try:
        with zipfile.ZipFile(source) as z:
            header = json.loads(z.read("take.json"))
            if header.get("format") != FORMAT or header.get("version") != VERSION:
                raise TakeError(f"not a version-{VERSION} take", file=shown, column="format")
            arrays = {}
            for name, member in header["arrays"].items():
                arrays[name] = np.load(io.BytesIO(z.read(member)), allow_pickle=False)
            curves = None
            if "curves" in header:
                ch = header["curves"]
                ca = {
                    k: np.load(io.BytesIO(z.read(m)), allow_pickle=False)
                    for k, m in ch["arrays"].items()
                }
                curves = CurveSet(ch["fps"], tuple(ch["channels"]), meta=ch.get("meta", {}), **ca)
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, OSError) as e:
        raise TakeError(f"not a readable take file: {e}", file=shown) from e
    schema = get_schema(header["schema"])
    if list(schema.channels) != header.get("channels", list(schema.channels)):
        raise TakeError("channel list differs from its schema", file=shown, column="channels")
    try:
        frames = FrameBatch(
            **{k: arrays[k] for k in _RAW}, schema=schema, source=header.get("source", {})
        )
        return Take(
            frames, arrays["source_time"], arrays["receive_time"], header.get("meta", {}), curves
        )
    except (KeyError, FacecastError) as e:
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
    raise TakeError("not a take file (.fctake) nor a recording journal", file=str(path))
