"""Epic Live Link Face: the UDP packet v6 (§5) and the angle channels
(specs/capture-protocols.md). The app's take CSV (§6) is :mod:`facecast.formats.llfcsv`, LLV
``.gesichter`` recordings (§6.1) :mod:`facecast.formats.gesichter`.

The packet codec is pure: :func:`decode_packet` / :func:`encode_packet` (big-endian);
:class:`LiveLinkFaceDecoder` turns packets into frames. Robust rules (§5.6): every read is
bounds-checked, version ≠ 6 and string lengths outside 0…1024 are rejected, the count must be at
most 61 with exactly ``4·count`` value bytes, non-finite values are rejected, trailing bytes are
rejected.

Angle conventions (undocumented by Epic; inferred, capture-protocols.md §11.5): the angles are
radians; the head quaternion is ``R_y(yaw) · R_x(pitch) · R_z(roll)`` in the tracker frame
(+y up, +z towards the camera); eye pitch and yaw are passed on as degrees unchanged in sign.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

from facecast.channels import get_schema
from facecast.errors import DecodeError
from facecast.quat import axis_angle, multiply, yaw_pitch_roll
from facecast.sources.frame import Frame

__all__ = [
    "LiveLinkFaceDecoder",
    "Packet",
    "angles_from_pose",
    "decode_packet",
    "encode_packet",
    "pose_from_angles",
]

SCHEMA = "livelinkface61"


def pose_from_angles(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head quaternion and eye angles from ``livelinkface61`` rows.

    Parameters
    ----------
    values : (F, 61) float
        Rows in ``livelinkface61`` order (angles at columns 52–60, radians).

    Returns
    -------
    head_rotation : (F, 4) float64
        (w, x, y, z) = ``R_y(yaw) ⊗ R_x(pitch) ⊗ R_z(roll)``.
    eyes : (F, 4) float64
        Degrees: left pitch, left yaw, right pitch, right yaw.
    """
    s = get_schema(SCHEMA).index
    v = np.asarray(values, dtype=np.float64)
    head = multiply(
        multiply(axis_angle("y", v[:, s["HeadYaw"]]), axis_angle("x", v[:, s["HeadPitch"]])),
        axis_angle("z", v[:, s["HeadRoll"]]),
    )
    cols = [s["LeftEyePitch"], s["LeftEyeYaw"], s["RightEyePitch"], s["RightEyeYaw"]]
    return head, np.degrees(v[:, cols])


# ---------------------------------------------------------------- UDP packet v6

VERSION = 6
MAX_STRING = 1024
VALUES = 61
_I32 = struct.Struct(">i")
_TIME = struct.Struct(">ifiiB")


@dataclass(frozen=True)
class Packet:
    """One Live Link Face datagram."""

    device_id: str
    subject: str
    frame_number: int
    sub_frame: float
    rate_numerator: int
    rate_denominator: int
    values: np.ndarray  # (count,) float32, EARFaceBlendShape order

    @property
    def seconds(self) -> float:
        """Frame time in seconds on the timecode clock."""
        if self.rate_numerator <= 0 or self.rate_denominator <= 0:
            return float("nan")
        return (self.frame_number + self.sub_frame) * self.rate_denominator / self.rate_numerator


def _string(data: bytes, pos: int, what: str) -> tuple[str, int]:
    if len(data) - pos < 4:
        raise DecodeError(f"truncated {what} length")
    (n,) = _I32.unpack_from(data, pos)
    pos += 4
    if not 0 <= n <= MAX_STRING:
        raise DecodeError(f"{what} length {n} outside 0..{MAX_STRING}")
    if len(data) - pos < n:
        raise DecodeError(f"truncated {what}: needs {n} bytes, {len(data) - pos} left")
    try:
        return data[pos : pos + n].decode("utf-8"), pos + n
    except UnicodeDecodeError as e:
        raise DecodeError(f"{what} is not UTF-8") from e


def decode_packet(data: bytes) -> Packet:
    """Decode one datagram.

    Raises
    ------
    DecodeError
        Wrong version, truncated or oversized fields, a count above 61, value bytes that do not
        match the count, non-finite values.
    """
    if not data:
        raise DecodeError("empty datagram")
    if data[0] != VERSION:
        raise DecodeError(f"packet version {data[0]} (only version {VERSION} is supported)")
    device, pos = _string(data, 1, "device id")
    subject, pos = _string(data, pos, "subject name")
    if len(data) - pos < _TIME.size:
        raise DecodeError("truncated frame time")
    frame, sub, num, den, count = _TIME.unpack_from(data, pos)
    pos += _TIME.size
    if count > VALUES:
        raise DecodeError(f"blend shape count {count} is above {VALUES}")
    if len(data) - pos != 4 * count:
        raise DecodeError(f"{len(data) - pos} value bytes for {count} values")
    values = np.frombuffer(data, dtype=">f4", count=count, offset=pos).astype(np.float32)
    if not (np.isfinite(values).all() and math.isfinite(sub)):
        raise DecodeError("non-finite value")
    return Packet(device, subject, frame, sub, num, den, values)


def encode_packet(
    values: np.ndarray,
    frame_number: int = 0,
    sub_frame: float = 0.0,
    rate: tuple[int, int] = (60, 1),
    device_id: str = "00000000-0000-0000-0000-000000000000",
    subject: str = "iPhone",
) -> bytes:
    """One datagram (``values``: 61 floats in EARFaceBlendShape order)."""
    dev, subj = device_id.encode("utf-8"), subject.encode("utf-8")
    vals = np.asarray(values, dtype=">f4")
    return b"".join(
        [
            bytes([VERSION]),
            _I32.pack(len(dev)),
            dev,
            _I32.pack(len(subj)),
            subj,
            _TIME.pack(frame_number, sub_frame, rate[0], rate[1], len(vals)),
            vals.tobytes(),
        ]
    )


def _pose_one(v: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Scalar form of :func:`pose_from_angles` for one packet (values at indices 52–60)."""
    yaw, pitch, roll = float(v[52]), float(v[53]), float(v[54])
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    # R_y(yaw) ⊗ R_x(pitch) = (cy cp, cy sp, sy cp, −sy sp); then ⊗ R_z(roll)
    w, x, y, z = cy * cp, cy * sp, sy * cp, -sy * sp
    head = (w * cr - z * sr, x * cr + y * sr, y * cr - x * sr, w * sr + z * cr)
    d = 180.0 / math.pi
    eyes = (float(v[56]) * d, float(v[55]) * d, float(v[59]) * d, float(v[58]) * d)
    return head, eyes


def angles_from_pose(head: np.ndarray, eyes: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pose_from_angles`: the nine angle channels (radians) from poses.

    Parameters
    ----------
    head : (F, 4) float, w x y z
    eyes : (F, 4) float, degrees (left pitch, left yaw, right pitch, right yaw)

    Returns
    -------
    (F, 9) float64
        HeadYaw, HeadPitch, HeadRoll, LeftEyeYaw, LeftEyePitch, LeftEyeRoll (0), RightEyeYaw,
        RightEyePitch, RightEyeRoll (0).
    """
    q = np.asarray(head, dtype=np.float64)
    yaw, pitch, roll = yaw_pitch_roll(q).T
    e = np.radians(np.asarray(eyes, dtype=np.float64))
    zero = np.zeros(len(q))
    return np.stack([yaw, pitch, roll, e[:, 1], e[:, 0], zero, e[:, 3], e[:, 2], zero], axis=1)


class LiveLinkFaceDecoder:
    """Packets → ``livelinkface61`` frames (the nine angles also fill head and eyes)."""

    def frames(self, data: bytes) -> list[Frame]:
        p = decode_packet(data)
        values = np.zeros(VALUES, dtype=np.float32)
        values[: len(p.values)] = p.values
        head, eyes = _pose_one(values)
        t = p.seconds
        return [
            Frame(
                schema=SCHEMA,
                weights=values,
                source_time=None if math.isnan(t) else t,
                head_rotation=head,
                eyes=eyes,
                info={
                    "device_id": p.device_id,
                    "subject": p.subject,
                    "frame_number": p.frame_number,
                },
            )
        ]
