"""OpenSeeFace ``facetracker.py`` UDP records (specs/capture-protocols.md §9).

A datagram holds one 1785-byte record per tracked face, native byte order (little-endian in
practice), no padding. Frames come out in the ``openseeface16`` schema: ``blink_l``/``blink_r``
(1 − eye openness, clipped to [0, 1]) then the 14 features as sent; the head quaternion is passed
on as (w, x, y, z) in OpenSeeFace's camera frame, and ``success == 0`` marks the frame untracked.
"""

from __future__ import annotations

import numpy as np

from facecast.errors import DecodeError
from facecast.sources.frame import Frame

__all__ = ["RECORD", "RECORD_SIZE", "OpenSeeFaceDecoder", "decode_datagram", "encode_record"]

RECORD = np.dtype(
    [
        ("time", "<f8"),
        ("face_id", "<i4"),
        ("size", "<f4", (2,)),
        ("blink", "<f4", (2,)),  # [0] right eye openness, [1] left
        ("success", "u1"),
        ("pnp_error", "<f4"),
        ("quaternion", "<f4", (4,)),  # x, y, z, w
        ("euler", "<f4", (3,)),
        ("translation", "<f4", (3,)),
        ("confidence", "<f4", (68,)),
        ("landmarks", "<f4", (68, 2)),
        ("points3d", "<f4", (70, 3)),
        ("features", "<f4", (14,)),
    ]
)
RECORD_SIZE = 1785
assert RECORD.itemsize == RECORD_SIZE
MAX_FACES = 40
_CHECKED = ("time", "size", "blink", "pnp_error", "quaternion", "euler", "translation", "features")


def decode_datagram(data: bytes) -> np.ndarray:
    """The records of one datagram as a structured array of :data:`RECORD`.

    Raises
    ------
    DecodeError
        Empty, not a multiple of 1785 bytes, more than 40 faces, or non-finite fields.
    """
    if not data or len(data) % RECORD_SIZE:
        raise DecodeError(f"{len(data)} bytes is not a whole number of {RECORD_SIZE}-byte records")
    n = len(data) // RECORD_SIZE
    if n > MAX_FACES:
        raise DecodeError(f"{n} faces in one datagram (at most {MAX_FACES})")
    rec = np.frombuffer(data, dtype=RECORD, count=n)
    for name in _CHECKED:
        if not np.isfinite(rec[name]).all():
            raise DecodeError(f"non-finite {name}")
    return rec


def encode_record(
    time: float,
    face_id: int = 0,
    blink: tuple[float, float] = (1.0, 1.0),
    success: bool = True,
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0),
    features: np.ndarray | None = None,
    size: tuple[float, float] = (640.0, 480.0),
) -> bytes:
    """One record as ``facetracker.py`` packs it (landmarks and 3-D points zero)."""
    rec = np.zeros(1, dtype=RECORD)
    rec["time"], rec["face_id"], rec["size"] = time, face_id, size
    rec["blink"], rec["success"] = blink, 1 if success else 0
    rec["quaternion"], rec["translation"] = quaternion, translation
    if features is not None:
        rec["features"] = features
    return rec.tobytes()


class OpenSeeFaceDecoder:
    """Datagrams → ``openseeface16`` frames, one per face record (``info["face_id"]``); with
    ``face_id`` only that face's, records of other faces counted in ``other_faces``. A live
    receiver follows one face itself (``Receiver(follow=...)``: the first seen by default)."""

    def __init__(self, face_id: int | None = None) -> None:
        self.face_id = face_id
        self.other_faces = 0

    def frames(self, data: bytes) -> list[Frame]:
        out = []
        for r in decode_datagram(data):
            fid = int(r["face_id"])
            if self.face_id is not None and fid != self.face_id:
                self.other_faces += 1
                continue
            weights = np.empty(16, dtype=np.float32)
            weights[0] = min(max(1.0 - float(r["blink"][1]), 0.0), 1.0)  # left
            weights[1] = min(max(1.0 - float(r["blink"][0]), 0.0), 1.0)  # right
            weights[2:] = r["features"]
            x, y, z, w = (float(v) for v in r["quaternion"])
            out.append(
                Frame(
                    schema="openseeface16",
                    weights=weights,
                    source_time=float(r["time"]),
                    tracked=bool(r["success"]),
                    head_rotation=(w, x, y, z),
                    head_translation=tuple(float(v) for v in r["translation"]),
                    info={"face_id": fid},
                )
            )
        return out
