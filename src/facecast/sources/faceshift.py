"""FaceShift Studio's binary network stream ``fsbinarystream`` (specs/capture-protocols.md §2).

Pure codec: :func:`decode_message` turns one whole message into a message object,
``encode_*`` functions do the reverse (little-endian). :class:`MessageStream` reassembles a TCP
byte stream split anywhere; :class:`FaceShiftDecoder` turns messages into frames, honouring the
blendshape names message (without one, the 48- or 51-name list is used only when the count
matches). ``.fsb`` files (the TCP stream stored verbatim) are :mod:`facecast.formats.fsb`.

Robust rules (§2.11): sizes are checked before every read and capped; unknown top-level ids and
sub-blocks are skipped by their size; a bad message raises :class:`DecodeError` and the stream goes
on; only a size above the cap desynchronises a TCP stream.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from facecast.channels import get_schema
from facecast.errors import DecodeError, StreamOutOfStep
from facecast.sources.frame import Frame

__all__ = [
    "COMMANDS",
    "Command",
    "FaceShiftDecoder",
    "MessageStream",
    "Names",
    "Rig",
    "TrackingState",
    "Unknown",
    "decode_message",
    "encode_command",
    "encode_names",
    "encode_rig",
    "encode_tracking_state",
]

HEADER = struct.Struct("<HHI")
TRACKING_STATE, MARKER_NAMES, BLENDSHAPE_NAMES, RIG = 33433, 33533, 33633, 33733
COMMANDS = {
    44344: "start_tracking",
    44444: "stop_tracking",
    44544: "calibrate_neutral",
    44644: "send_marker_names",
    44744: "send_blendshape_names",
    44844: "send_rig",
    44944: "headpose_relative",
    44945: "headpose_absolute",
}
COMMAND_IDS = {v: k for k, v in COMMANDS.items()}
INFO, POSE, BLENDSHAPES, EYES, MARKERS = 101, 102, 103, 104, 105
MAX_MESSAGE = 16 * 1024 * 1024  # rigs are large; anything above is corruption
MAX_NAMES = 4096
MAX_NAME = 1024
MAX_COEFFICIENTS = 4096


@dataclass(frozen=True)
class TrackingState:
    """MSG_OUT_TRACKING_STATE. Fields of absent sub-blocks are None."""

    timestamp: float | None = None  # ms, tracker clock
    success: bool | None = None
    rotation: tuple[float, float, float, float] | None = None  # x, y, z, w
    translation: tuple[float, float, float] | None = None
    coefficients: np.ndarray | None = None  # (n,) float32
    eyes: tuple[float, float, float, float] | None = None  # lp, ly, rp, ry degrees
    markers: np.ndarray | None = None  # (m, 3) float32
    skipped_blocks: tuple[int, ...] = ()


@dataclass(frozen=True)
class Names:
    """MSG_OUT_BLENDSHAPE_NAMES (``kind = "blendshape"``) or MSG_OUT_MARKER_NAMES."""

    kind: str
    names: tuple[str, ...]


@dataclass(frozen=True)
class Rig:
    """MSG_OUT_RIG: the tracked face model."""

    quads: np.ndarray  # (nq, 4) int32
    triangles: np.ndarray  # (nt, 3) int32
    vertices: np.ndarray  # (nv, 3) float32
    names: tuple[str, ...]
    meshes: tuple[np.ndarray, ...]  # each (nv_i, 3) float32


@dataclass(frozen=True)
class Command:
    """A client → Studio command (bare header)."""

    name: str


@dataclass(frozen=True)
class Unknown:
    """A well-framed message with an id facecast does not know; skipped by its size."""

    id: int
    size: int


Message = TrackingState | Names | Rig | Command | Unknown


class _Reader:
    """Bounds-checked little-endian reads inside one message or block."""

    __slots__ = ("data", "end", "pos")

    def __init__(self, data: bytes | memoryview, start: int = 0, end: int | None = None) -> None:
        self.data = data
        self.pos = start
        self.end = len(data) if end is None else end

    def take(self, n: int, what: str) -> int:
        if n < 0 or self.pos + n > self.end:
            raise DecodeError(f"truncated {what}: needs {n} bytes, {self.end - self.pos} left")
        at = self.pos
        self.pos += n
        return at

    def unpack(self, fmt: struct.Struct, what: str) -> tuple:
        return fmt.unpack_from(self.data, self.take(fmt.size, what))

    def floats(self, n: int, what: str) -> np.ndarray:
        at = self.take(4 * n, what)
        arr = np.frombuffer(self.data, dtype="<f4", count=n, offset=at).astype(np.float32)
        if not np.isfinite(arr).all():
            raise DecodeError(f"non-finite value in {what}")
        return arr

    def string(self, what: str) -> str:
        (n,) = self.unpack(_U16, f"{what} length")
        if n > MAX_NAME:
            raise DecodeError(f"{what} of {n} bytes is over the {MAX_NAME}-byte cap")
        at = self.take(n, what)
        try:
            return bytes(self.data[at : at + n]).decode("utf-8")
        except UnicodeDecodeError as e:
            raise DecodeError(f"{what} is not UTF-8") from e


_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_INFO = struct.Struct("<dB")
_POSE = struct.Struct("<7f")
_EYES = struct.Struct("<4f")


def _names(r: _Reader, what: str) -> tuple[str, ...]:
    (n,) = r.unpack(_U16, f"{what} count")
    if n > MAX_NAMES:
        raise DecodeError(f"{n} {what} is over the cap of {MAX_NAMES}")
    return tuple(r.string(what) for _ in range(n))


_LAYOUTS: dict[tuple[int, int], struct.Struct] = {}


def _standard_state(data: bytes) -> TrackingState | None:
    """The usual message (blocks 101–105 in order, as the official encoder writes them) in one
    ``struct`` call; None when the layout differs (then the general parser runs)."""
    if len(data) < 109 or data[8:10] != b"\x05\x00":
        return None
    if HEADER.unpack_from(data, 10)[::2] != (INFO, 9) or HEADER.unpack_from(data, 27)[::2] != (
        POSE,
        28,
    ):
        return None
    bs_id, _v, bs_size = HEADER.unpack_from(data, 63)
    (n,) = _U32.unpack_from(data, 71)
    if (
        bs_id != BLENDSHAPES
        or n > MAX_COEFFICIENTS
        or bs_size != 4 + 4 * n
        or len(data) < 109 + 4 * n
    ):
        return None
    e_id, _v, e_size = HEADER.unpack_from(data, 75 + 4 * n)
    m_id, _v, m_size = HEADER.unpack_from(data, 99 + 4 * n)
    (m,) = _U16.unpack_from(data, 107 + 4 * n)
    if (e_id, e_size, m_id, m_size) != (EYES, 16, MARKERS, 2 + 12 * m):
        return None
    if len(data) != 109 + 4 * n + 12 * m:
        return None
    layout = _LAYOUTS.get((n, m))
    if layout is None:
        layout = struct.Struct(f"<18xdB8x7f12x{n}f8x4f10x{3 * m}f")
        if len(_LAYOUTS) < 64:
            _LAYOUTS[(n, m)] = layout
    v = layout.unpack(data)
    if not math.isfinite(sum(v)):
        raise DecodeError("non-finite value in tracking state")
    return TrackingState(
        timestamp=v[0],
        success=v[1] != 0,
        rotation=v[2:6],
        translation=v[6:9],
        coefficients=np.array(v[9 : 9 + n], dtype=np.float32),
        eyes=v[9 + n : 13 + n],
        markers=np.array(v[13 + n :], dtype=np.float32).reshape(m, 3),
    )


def _tracking_state(data: bytes | memoryview, pos: int, end: int) -> TrackingState:
    """Sub-blocks of a tracking state in ``data[pos:end]`` (the hot path: plain offsets)."""
    if end - pos < 2:
        raise DecodeError("truncated block count")
    (n_blocks,) = _U16.unpack_from(data, pos)
    pos += 2
    fields: dict = {}
    skipped = []
    for _ in range(n_blocks):
        if end - pos < HEADER.size:
            raise DecodeError(f"truncated block header: needs 8 bytes, {end - pos} left")
        block_id, _version, size = HEADER.unpack_from(data, pos)
        start = pos + HEADER.size
        pos = start + size
        if pos > end:  # every block lies inside its message
            raise DecodeError(f"truncated block {block_id}: needs {size} bytes, {end - start} left")
        if block_id == INFO:
            if size != 9:
                raise DecodeError(f"info block of {size} bytes (expected 9)")
            ts, ok = _INFO.unpack_from(data, start)
            if not math.isfinite(ts):
                raise DecodeError("non-finite time stamp")
            fields["timestamp"], fields["success"] = ts, ok != 0
        elif block_id == POSE:
            if size != 28:
                raise DecodeError(f"pose block of {size} bytes (expected 28)")
            v = _POSE.unpack_from(data, start)
            if not math.isfinite(sum(v)):
                raise DecodeError("non-finite value in pose")
            fields["rotation"], fields["translation"] = v[:4], v[4:]
        elif block_id == BLENDSHAPES:
            if size < 4:
                raise DecodeError(f"blendshape block of {size} bytes")
            (n,) = _U32.unpack_from(data, start)
            if n > MAX_COEFFICIENTS or size != 4 + 4 * n:
                raise DecodeError(f"blendshape block of {size} bytes for {n} coefficients")
            coeffs = np.frombuffer(data, dtype="<f4", count=n, offset=start + 4).astype(np.float32)
            if not math.isfinite(coeffs.sum(dtype=np.float64)):
                raise DecodeError("non-finite value in coefficients")
            fields["coefficients"] = coeffs
        elif block_id == EYES:
            if size != 16:
                raise DecodeError(f"eyes block of {size} bytes (expected 16)")
            v = _EYES.unpack_from(data, start)
            if not math.isfinite(sum(v)):
                raise DecodeError("non-finite value in eyes")
            fields["eyes"] = v
        elif block_id == MARKERS:
            if size < 2:
                raise DecodeError(f"marker block of {size} bytes")
            (m,) = _U16.unpack_from(data, start)
            if size != 2 + 12 * m:
                raise DecodeError(f"marker block of {size} bytes for {m} markers")
            marks = np.frombuffer(data, dtype="<f4", count=3 * m, offset=start + 2)
            if m and not math.isfinite(marks.sum(dtype=np.float64)):
                raise DecodeError("non-finite value in markers")
            fields["markers"] = marks.astype(np.float32).reshape(m, 3)
        else:
            skipped.append(block_id)  # unknown blocks (e.g. 110) are skipped by their size
    if pos != end:
        raise DecodeError(f"tracking state has {end - pos} unexplained trailing bytes")
    return TrackingState(**fields, skipped_blocks=tuple(skipped))


def _rig(r: _Reader) -> Rig:
    def ints(k: int, what: str) -> np.ndarray:
        (n,) = r.unpack(_U32, f"{what} count")
        if n * k * 4 > r.end - r.pos:
            raise DecodeError(f"{n} {what} do not fit in the message")
        at = r.take(4 * k * n, what)
        return np.frombuffer(r.data, "<i4", k * n, at).reshape(n, k).astype(np.int32)

    def verts(count_fmt: struct.Struct, what: str) -> np.ndarray:
        (n,) = r.unpack(count_fmt, f"{what} count")
        if n * 12 > r.end - r.pos:
            raise DecodeError(f"{n} {what} do not fit in the message")
        return r.floats(3 * n, what).reshape(n, 3)

    quads = ints(4, "quads")
    tris = ints(3, "triangles")
    vertices = verts(_U32, "vertices")
    names = _names(r, "blendshape names")
    (nb,) = r.unpack(_U16, "blendshape mesh count")
    meshes = tuple(verts(_U32, "blendshape vertices") for _ in range(nb))
    return Rig(quads, tris, vertices, names, meshes)


def decode_message(data: bytes | memoryview) -> Message:
    """Decode one whole message (header + payload).

    Raises
    ------
    DecodeError
        The size field disagrees with the data, a block is truncated or mis-sized, a value is not
        finite, or the payload holds bytes its fields do not account for.
    """
    if len(data) < HEADER.size:
        raise DecodeError(f"{len(data)} bytes is shorter than a message header")
    msg_id, _version, size = HEADER.unpack_from(data, 0)
    if size != len(data) - HEADER.size:
        raise DecodeError(
            f"message {msg_id} says {size} payload bytes, has {len(data) - HEADER.size}"
        )
    if msg_id == TRACKING_STATE:
        fast = _standard_state(data) if isinstance(data, bytes) else None
        return fast if fast is not None else _tracking_state(data, HEADER.size, len(data))
    r = _Reader(data, HEADER.size)
    if msg_id in (BLENDSHAPE_NAMES, MARKER_NAMES):
        kind = "blendshape" if msg_id == BLENDSHAPE_NAMES else "marker"
        msg: Message = Names(kind, _names(r, f"{kind} names"))
    elif msg_id == RIG:
        msg = _rig(r)
    elif msg_id in COMMANDS:
        if size:
            raise DecodeError(f"command {COMMANDS[msg_id]} with a {size}-byte payload")
        return Command(COMMANDS[msg_id])
    else:
        return Unknown(msg_id, size)
    if r.pos != r.end:
        raise DecodeError(f"message {msg_id} has {r.end - r.pos} unexplained trailing bytes")
    return msg


class MessageStream:
    """Reassembles FaceShift messages from a byte stream split anywhere (one per TCP connection).

    ``feed(chunk)`` returns, in order, every message completed by the chunk, or a
    :class:`DecodeError` in its place for a well-framed message that failed to decode.

    Raises
    ------
    StreamOutOfStep
        When a header announces more than :data:`MAX_MESSAGE` bytes: the stream is out of step
        and the connection should be dropped (the buffer is cleared). Its ``messages`` holds what
        the chunk completed before the bad header, so no whole message is lost.
    """

    def __init__(self) -> None:
        self._buf = bytearray()

    @property
    def buffered(self) -> int:
        """Bytes waiting for the rest of their message."""
        return len(self._buf)

    def feed(self, chunk: bytes) -> list[Message | DecodeError]:
        self._buf += chunk
        out: list[Message | DecodeError] = []
        pos = 0
        buf = self._buf
        while len(buf) - pos >= HEADER.size:
            _msg_id, _v, size = HEADER.unpack_from(buf, pos)
            if size > MAX_MESSAGE:
                self._buf = bytearray()
                raise StreamOutOfStep(
                    f"message size {size} is over the cap: stream out of step", messages=out
                )
            end = pos + HEADER.size + size
            if end > len(buf):
                break
            try:
                out.append(decode_message(memoryview(buf)[pos:end].tobytes()))
            except DecodeError as e:
                out.append(e)
            pos = end
        del self._buf[:pos]
        return out


def decode_datagram(data: bytes) -> list[Message]:
    """Decode a UDP datagram: one or more complete messages, nothing left over."""
    if len(data) >= HEADER.size and HEADER.unpack_from(data, 0)[2] == len(data) - HEADER.size:
        return [decode_message(data)]  # the usual case: one message per datagram
    out = []
    pos = 0
    while pos < len(data):
        if len(data) - pos < HEADER.size:
            raise DecodeError("trailing partial message in datagram")
        _id, _v, size = HEADER.unpack_from(data, pos)
        end = pos + HEADER.size + size
        if size > MAX_MESSAGE or end > len(data):
            raise DecodeError(f"message of {size} bytes does not fit the {len(data)}-byte datagram")
        out.append(decode_message(data[pos:end]))
        pos = end
    if not out:
        raise DecodeError("empty datagram")
    return out


# ---------------------------------------------------------------- encoders


def _message(msg_id: int, payload: bytes) -> bytes:
    return HEADER.pack(msg_id, 1, len(payload)) + payload


def _string(s: str) -> bytes:
    raw = s.encode("utf-8")
    return _U16.pack(len(raw)) + raw


def encode_command(name: str) -> bytes:
    """A client command, e.g. ``encode_command("send_blendshape_names")`` (8 bytes)."""
    return _message(COMMAND_IDS[name], b"")


def encode_names(names: Sequence[str], kind: str = "blendshape") -> bytes:
    """MSG_OUT_BLENDSHAPE_NAMES or MSG_OUT_MARKER_NAMES."""
    msg_id = BLENDSHAPE_NAMES if kind == "blendshape" else MARKER_NAMES
    return _message(msg_id, _U16.pack(len(names)) + b"".join(_string(n) for n in names))


def _block(block_id: int, payload: bytes) -> bytes:
    return HEADER.pack(block_id, 1, len(payload)) + payload


def encode_tracking_state(
    timestamp: float,
    success: bool,
    rotation: Sequence[float],
    translation: Sequence[float],
    coefficients: Sequence[float],
    eyes: Sequence[float],
    markers: np.ndarray | None = None,
    blocks: Sequence[int] = (INFO, POSE, BLENDSHAPES, EYES, MARKERS),
) -> bytes:
    """MSG_OUT_TRACKING_STATE with the given sub-blocks (default all five, in order).

    ``rotation`` is (x, y, z, w); ``timestamp`` in ms; ``eyes`` degrees (lp, ly, rp, ry).
    """
    coeffs = np.asarray(coefficients, dtype="<f4")
    marks = np.zeros((0, 3), "<f4") if markers is None else np.asarray(markers, dtype="<f4")
    parts = {
        INFO: _block(INFO, _INFO.pack(timestamp, 1 if success else 0)),
        POSE: _block(POSE, _POSE.pack(*rotation, *translation)),
        BLENDSHAPES: _block(BLENDSHAPES, _U32.pack(len(coeffs)) + coeffs.tobytes()),
        EYES: _block(EYES, _EYES.pack(*eyes)),
        MARKERS: _block(MARKERS, _U16.pack(len(marks)) + marks.tobytes()),
    }
    return _message(TRACKING_STATE, _U16.pack(len(blocks)) + b"".join(parts[b] for b in blocks))


def encode_rig(rig: Rig) -> bytes:
    """MSG_OUT_RIG."""
    parts = [
        _U32.pack(len(rig.quads)) + np.asarray(rig.quads, "<i4").tobytes(),
        _U32.pack(len(rig.triangles)) + np.asarray(rig.triangles, "<i4").tobytes(),
        _U32.pack(len(rig.vertices)) + np.asarray(rig.vertices, "<f4").tobytes(),
        _U16.pack(len(rig.names)) + b"".join(_string(n) for n in rig.names),
        _U16.pack(len(rig.meshes)),
        *(_U32.pack(len(m)) + np.asarray(m, "<f4").tobytes() for m in rig.meshes),
    ]
    return _message(RIG, b"".join(parts))


# ---------------------------------------------------------------- messages → frames


@dataclass
class FaceShiftDecoder:
    """Messages → frames, keeping the names and the last-known pose between messages.

    Coefficients are mapped by the names message when there was one (onto ``faceshift51`` when
    every name is in it, else ``faceshift48``; unknown names are counted and ignored); without
    names, a count of 51 or 48 selects that list; any other count is a :class:`DecodeError`.
    """

    names: tuple[str, ...] | None = None
    unknown_names: int = 0
    _map: tuple[str, np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    _rotation: tuple = (1.0, 0.0, 0.0, 0.0)
    _translation: tuple = (0.0, 0.0, 0.0)
    _eyes: tuple = (0.0, 0.0, 0.0, 0.0)

    def set_names(self, names: Sequence[str]) -> None:
        """Use a blendshape names message from now on."""
        self.names = tuple(names)
        fs51, fs48 = get_schema("faceshift51"), get_schema("faceshift48")
        known51 = sum(n in fs51.index for n in names)
        known48 = sum(n in fs48.index for n in names)
        schema = fs51 if known51 >= known48 else fs48
        src = np.array([i for i, n in enumerate(names) if n in schema.index], dtype=np.intp)
        dst = np.array([schema.index[names[i]] for i in src], dtype=np.intp)
        self.unknown_names = len(names) - len(src)
        self._map = (schema.id, src, dst)

    def frames(self, message: Message) -> list[Frame]:
        """Frames from one message (names messages update the state and give none)."""
        if isinstance(message, Names):
            if message.kind == "blendshape":
                self.set_names(message.names)
            return []
        if not isinstance(message, TrackingState):
            return []
        if message.rotation is not None:
            x, y, z, w = message.rotation
            self._rotation = (w, x, y, z)
            self._translation = tuple(message.translation)
        if message.eyes is not None:
            self._eyes = tuple(message.eyes)
        coeffs = message.coefficients
        if coeffs is None:
            raise DecodeError("tracking state without blendshape block")
        if self._map is not None and len(coeffs) == len(self.names or ()):
            schema_id, src, dst = self._map
            weights = np.zeros(len(get_schema(schema_id)), dtype=np.float32)
            weights[dst] = coeffs[src]
        elif len(coeffs) in (51, 48):
            schema_id = "faceshift51" if len(coeffs) == 51 else "faceshift48"
            weights = coeffs  # already a float32 copy owned by the message
        else:
            raise DecodeError(
                f"{len(coeffs)} coefficients and no names message that matches (51 or 48 expected)"
            )
        return [
            Frame(
                schema=schema_id,
                weights=weights,
                source_time=None if message.timestamp is None else message.timestamp / 1000.0,
                tracked=bool(message.success) if message.success is not None else True,
                head_rotation=self._rotation,
                head_translation=self._translation,
                eyes=self._eyes,
            )
        ]
