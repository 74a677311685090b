"""Epic Live Link Face: the UDP packet v6 (§5), the app's take CSV (§6), LLV ``.gesichter``
recordings (§6.1) and the angle channels (specs/capture-protocols.md).

The packet codec is pure: :func:`decode_packet` / :func:`encode_packet` (big-endian);
:class:`LiveLinkFaceDecoder` turns packets into frames. Robust rules (§5.6): every read is
bounds-checked, version ≠ 6 and string lengths outside 0…1024 are rejected, the count must be at
most 61 with exactly ``4·count`` value bytes, non-finite values are rejected, trailing bytes are
rejected.

The take CSV has ``Timecode``, a count column (``BlendShapeCount`` or ``BlendshapeCount``) and 61
value columns whose order differs from the UDP packet: columns are always mapped by header name,
case-insensitively. Frames come out in the ``livelinkface61`` schema (the 9 angle channels kept as
received) with ``head_rotation`` and ``eyes`` filled from the angles.

Angle conventions (undocumented by Epic; inferred, capture-protocols.md §11.5): the angles are
radians; the head quaternion is ``R_y(yaw) · R_x(pitch) · R_z(roll)`` in the tracker frame
(+y up, +z towards the camera); eye pitch and yaw are passed on as degrees unchanged in sign.
"""

from __future__ import annotations

import gzip
import math
import os
import re
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.channels import get_schema
from facecast.errors import DecodeError, InputFileError
from facecast.frames import FrameBatch
from facecast.quat import axis_angle, multiply, yaw_pitch_roll
from facecast.sources.frame import Frame
from facecast.sources.tabular import Table, check_row_lengths, numeric_columns, read_table
from facecast.textfiles import write_atomic

__all__ = [
    "LiveLinkFaceDecoder",
    "Packet",
    "angles_from_pose",
    "decode_packet",
    "encode_packet",
    "frames_from_table",
    "is_take_header",
    "pose_from_angles",
    "read_gesichter",
    "read_take_csv",
    "timecode_seconds",
    "write_gesichter",
]

SCHEMA = "livelinkface61"
COUNT_COLUMNS = ("blendshapecount",)
_TIMECODE = re.compile(r"^\s*(\d+):(\d{1,2}):(\d{1,2})[:;](\d+)(\.\d+)?\s*$")


def is_take_header(header: list[str]) -> bool:
    """True for a Live Link Face take CSV header (``Timecode`` first, a count column)."""
    low = [h.strip().lower() for h in header]
    return bool(low) and low[0] == "timecode" and any(h in COUNT_COLUMNS for h in low)


def timecode_seconds(code: str, fps: float = 60.0) -> float:
    """``HH:MM:SS:FF[.fff]`` → seconds: ``(HH·60 + MM)·60 + SS + (FF + .fff) / fps``.

    The ``.fff`` fraction is the sub-frame (capture-protocols.md §6), not milliseconds.

    Raises
    ------
    ValueError
        If ``code`` is not a timecode.
    """
    m = _TIMECODE.match(code)
    if not m:
        raise ValueError(code)
    hh, mm, ss, ff = (int(m.group(i)) for i in range(1, 5))
    sub = float(m.group(5)) if m.group(5) else 0.0
    if mm > 59 or ss > 59 or ff >= fps:
        raise ValueError(code)
    return (hh * 60 + mm) * 60 + ss + (ff + sub) / fps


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


def read_take_csv(path: str | os.PathLike, *, fps: float = 60.0) -> FrameBatch:
    """Read a Live Link Face take CSV into ``livelinkface61`` frames.

    Accepts 61 or 52 value columns (missing channels read 0), either count-column spelling, any
    column order; skips blank and short rows (a truncated last line). Time is relative to the
    first row; the first timecode is kept in ``source["start_timecode"]``.

    Raises
    ------
    InputFileError
        Unknown columns, bad timecodes or cells, naming file, row and column.
    """
    return frames_from_table(read_table(path), fps)


def frames_from_table(table: Table, fps: float = 60.0) -> FrameBatch:
    """Frames from an already parsed take CSV table."""
    table = check_row_lengths(table, skip_short=True)
    schema = get_schema(SCHEMA)
    by_lower = {c.lower(): c for c in schema.channels}
    value_cols, targets = [], []
    for j, name in enumerate(table.header):
        low = name.lower()
        if j == 0 or low in COUNT_COLUMNS:
            continue
        if low not in by_lower:
            raise InputFileError(
                "not a Live Link Face channel", file=table.path, row=1, column=name
            )
        value_cols.append(j)
        targets.append(schema.index[by_lower[low]])
    times = np.empty(len(table.rows))
    for i, row in enumerate(table.rows):
        try:
            times[i] = timecode_seconds(row[0], fps)
        except ValueError:
            raise InputFileError(
                f"{row[0].strip()!r} is not a timecode HH:MM:SS:FF[.fff]",
                file=table.path,
                row=table.line_numbers[i],
                column=table.header[0],
            ) from None
    bad = np.flatnonzero(np.diff(times) < 0)
    if bad.size:
        raise InputFileError(
            "timecode goes backwards",
            file=table.path,
            row=table.line_numbers[bad[0] + 1],
            column=table.header[0],
        )
    values = np.zeros((len(table.rows), len(schema)))
    values[:, targets] = numeric_columns(table, value_cols)
    head, eyes = pose_from_angles(values)
    return FrameBatch(
        time=times - times[0],
        weights=values,
        schema=schema,
        head_rotation=head,
        eyes=eyes,
        source={
            "format": "livelinkface-csv",
            "file": table.path,
            "start_timecode": table.rows[0][0].strip(),
            "timecode_fps": fps,
        },
    )


# ---------------------------------------------------------------- UDP packet v6

VERSION = 6
MAX_STRING = 1024
MAX_RECORDING = 1 << 30  # bytes of a .gesichter once unpacked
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
