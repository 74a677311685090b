"""The recording journal: an append-only file written while a take is recorded.

Layout: a header record, then data records, each ``magic (4 bytes) · u32 LE payload length ·
u32 LE CRC-32 of the payload · payload``. The header (magic ``FCJH``) holds JSON (schema, source,
metadata); data records (magic ``FCJD``) hold one ``.npy`` structured array of frames
(``source_time f8, receive_time f8, tracked ?1, weights (K,) f4, head_rotation (4,) f8,
head_translation (3,) f8, eyes (4,) f8``). The writer appends a record and flushes it to disk at
least once a second, so a killed recording loses at most the last second; the reader keeps every
complete record and stops at the first truncated or corrupt one.
"""

from __future__ import annotations

import io
import json
import os
import struct
import time
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from facecast.channels import Schema, get_schema
from facecast.errors import TakeError
from facecast.frames import FrameBatch

__all__ = ["JOURNAL_MAGIC", "JournalWriter", "frame_dtype", "read_journal"]

JOURNAL_MAGIC = b"FCJH"
DATA_MAGIC = b"FCJD"
_HEAD = struct.Struct("<4sII")
MAX_RECORD = 256 * 1024 * 1024


def frame_dtype(k: int) -> np.dtype:
    """The structured dtype of journaled frames with ``k`` channels."""
    return np.dtype(
        [
            ("source_time", "<f8"),
            ("receive_time", "<f8"),
            ("tracked", "?"),
            ("weights", "<f4", (k,)),
            ("head_rotation", "<f8", (4,)),
            ("head_translation", "<f8", (3,)),
            ("eyes", "<f8", (4,)),
        ]
    )


class JournalWriter:
    """Append frames to a journal; flushes to disk every ``flush_interval`` seconds.

    Parameters
    ----------
    path : path
        The journal file (created; an existing file is an error).
    schema : Schema or id
    meta : dict
        Stored in the header (source, port, performer, ...).
    flush_interval : float
        Seconds between forced writes to disk (the most a crash can lose).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        schema: Schema | str,
        meta: dict[str, Any] | None = None,
        flush_interval: float = 0.5,
    ) -> None:
        self.path = Path(path)
        self.schema = get_schema(schema)
        self.dtype = frame_dtype(len(self.schema))
        self.flush_interval = flush_interval
        self._pending: list[np.ndarray] = []
        self._last_flush = time.monotonic()
        self.frames_written = 0
        try:
            self._fh = open(self.path, "xb")
        except OSError as e:
            raise TakeError(f"cannot create the journal: {e.strerror or e}", file=str(path)) from e
        header = {"format": "facecast.journal", "version": 1, "schema": self.schema.id}
        header["meta"] = meta or {}
        self._write(JOURNAL_MAGIC, json.dumps(header, default=str).encode("utf-8"))
        self._sync()

    def _write(self, magic: bytes, payload: bytes) -> None:
        self._fh.write(_HEAD.pack(magic, len(payload), zlib.crc32(payload)) + payload)

    def _sync(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._last_flush = time.monotonic()

    def append(self, records: np.ndarray) -> None:
        """Queue frames (a structured array of :func:`frame_dtype`); flush when due."""
        if len(records):
            self._pending.append(np.asarray(records, dtype=self.dtype))
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Write queued frames as one record and sync it to disk."""
        if self._pending:
            block = np.concatenate(self._pending)
            self._pending.clear()
            buf = io.BytesIO()
            np.save(buf, block, allow_pickle=False)
            self._write(DATA_MAGIC, buf.getvalue())
            self.frames_written += len(block)
        self._sync()

    def close(self) -> None:
        """Flush and close."""
        if not self._fh.closed:
            self.flush()
            self._fh.close()

    def __enter__(self) -> JournalWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def records_to_take(records: np.ndarray, schema: Schema, meta: dict[str, Any], source: dict):
    """A Take from journaled records: stable-sorted by source time, time starting at 0."""
    from facecast.takes.take import Take

    order = np.argsort(records["source_time"], kind="stable")
    rec = records[order]
    t0 = rec["source_time"][0] if len(rec) else 0.0
    frames = FrameBatch(
        time=rec["source_time"] - t0,
        weights=rec["weights"],
        schema=schema,
        tracked=rec["tracked"],
        head_rotation=rec["head_rotation"],
        head_translation=rec["head_translation"],
        eyes=rec["eyes"],
        source=source,
    )
    return Take(frames, rec["source_time"], rec["receive_time"], meta)


def read_journal(path: str | os.PathLike):
    """Recover a take from a journal: every complete record up to the first damaged one.

    The take's ``meta["recovered_from_journal"]`` is True and ``meta["journal_damaged_tail"]``
    says whether a partial record was dropped at the end.
    """
    shown = os.fspath(path)
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise TakeError(f"cannot read: {e.strerror or e}", file=shown) from e
    pos, header, blocks, damaged = 0, None, [], False
    while pos < len(data):
        if len(data) - pos < _HEAD.size:
            damaged = True
            break
        magic, size, crc = _HEAD.unpack_from(data, pos)
        body = data[pos + _HEAD.size : pos + _HEAD.size + size]
        if size > MAX_RECORD or len(body) < size or zlib.crc32(body) != crc:
            damaged = True
            break
        if magic == JOURNAL_MAGIC and header is None:
            header = json.loads(body)
        elif magic == DATA_MAGIC and header is not None:
            blocks.append(np.load(io.BytesIO(body), allow_pickle=False))
        else:
            damaged = True
            break
        pos += _HEAD.size + size
    if header is None:
        raise TakeError("not a recording journal (no header)", file=shown)
    schema = get_schema(header["schema"])
    dtype = frame_dtype(len(schema))
    records = np.concatenate(blocks) if blocks else np.zeros(0, dtype=dtype)
    meta = dict(header.get("meta", {}))
    meta["recovered_from_journal"] = True
    meta["journal_damaged_tail"] = damaged
    return records_to_take(records, schema, meta, dict(meta.get("source", {})))
