"""A bounded OSC 1.0 parser: one datagram → its messages (specs/capture-protocols.md §7).

Pure and strict: every size is checked against what is left before it is read, bundle elements
must be positive multiples of 4 that fit their bundle, nesting is capped at :data:`MAX_DEPTH` and a
datagram at :data:`MAX_MESSAGES` messages, so no datagram can make it loop, recurse or allocate
beyond its own length. python-osc, the peers' library, stays the encoder and the test peer (one
28-byte bundle with an element size of −8 made its parser loop for good).

Argument types: ``i`` (int32), ``f`` (float32), ``d`` (float64), ``h`` (int64), ``s``/``S``
(padded UTF-8 string), ``b`` (blob), ``T``/``F``/``N``/``I`` (no data). A message without a type-tag
string (old OSC) has no arguments; any other type tag is a :class:`~facecast.errors.DecodeError`.
"""

from __future__ import annotations

import struct

from facecast.errors import DecodeError

__all__ = ["MAX_DEPTH", "MAX_MESSAGES", "parse"]

BUNDLE = b"#bundle\x00"
MAX_DEPTH = 8
MAX_MESSAGES = 4096
_FIXED = {"i": struct.Struct(">i"), "f": struct.Struct(">f"), "d": struct.Struct(">d"),
          "h": struct.Struct(">q")}  # fmt: skip
_EMPTY = {"T": True, "F": False, "N": None, "I": float("inf")}
_SIZE = struct.Struct(">i")


def _string(data: bytes, pos: int, end: int, what: str) -> tuple[str, int]:
    """A NUL-terminated string padded to 4 bytes, starting at ``pos``."""
    nul = data.find(b"\x00", pos, end)
    if nul < 0:
        raise DecodeError(f"OSC {what} is not NUL-terminated")
    try:
        text = data[pos:nul].decode("utf-8")
    except UnicodeDecodeError as e:
        raise DecodeError(f"OSC {what} is not UTF-8") from e
    nxt = (nul + 4) & ~3
    if nxt > end:
        raise DecodeError(f"OSC {what} padding runs past the end")
    return text, nxt


def _message(data: bytes, pos: int, end: int) -> tuple[str, list]:
    address, pos = _string(data, pos, end, "address")
    if not address.startswith("/"):
        raise DecodeError(f"OSC address {address[:40]!r} does not start with '/'")
    if pos >= end:
        return address, []
    tags, pos = _string(data, pos, end, "type tags")
    if not tags.startswith(","):
        raise DecodeError("OSC type tags do not start with ','")
    args: list = []
    for tag in tags[1:]:
        if tag in _FIXED:
            s = _FIXED[tag]
            if end - pos < s.size:
                raise DecodeError(f"OSC argument {tag!r} is truncated")
            args.append(s.unpack_from(data, pos)[0])
            pos += s.size
        elif tag in "sS":
            text, pos = _string(data, pos, end, "string argument")
            args.append(text)
        elif tag == "b":
            if end - pos < 4:
                raise DecodeError("OSC blob size is truncated")
            (n,) = _SIZE.unpack_from(data, pos)
            if n < 0 or n > end - pos - 4:
                raise DecodeError(f"OSC blob of {n} bytes does not fit")
            args.append(data[pos + 4 : pos + 4 + n])
            pos = pos + 4 + ((n + 3) & ~3)
        elif tag in _EMPTY:
            args.append(_EMPTY[tag])
        else:
            raise DecodeError(f"OSC type tag {tag!r} is not supported")
    return address, args


def parse(data: bytes) -> list[tuple[str, list]]:
    """Every message of one datagram, in order, as ``(address, arguments)``.

    Raises
    ------
    DecodeError
        Malformed, truncated or oversized structure; a bundle element whose size is not a positive
        multiple of 4 within its bundle; nesting deeper than :data:`MAX_DEPTH`.
    """
    out: list[tuple[str, list]] = []
    # an explicit stack of (start, end, depth) instead of recursion: bounded by construction
    stack = [(0, len(data), 0)]
    while stack:
        pos, end, depth = stack.pop()
        if end - pos < 4 or (end - pos) % 4:
            raise DecodeError(f"OSC element of {end - pos} bytes (a positive multiple of 4)")
        if data.startswith(BUNDLE, pos):
            if depth >= MAX_DEPTH:
                raise DecodeError(f"OSC bundles nested deeper than {MAX_DEPTH}")
            pos += len(BUNDLE) + 8  # the time tag
            if pos > end:
                raise DecodeError("OSC bundle time tag is truncated")
            elements = []
            while pos < end:
                if end - pos < 4:
                    raise DecodeError("OSC bundle element size is truncated")
                (n,) = _SIZE.unpack_from(data, pos)
                if n <= 0 or n % 4 or n > end - pos - 4:
                    raise DecodeError(f"OSC bundle element size {n} does not fit its bundle")
                elements.append((pos + 4, pos + 4 + n, depth + 1))
                pos += 4 + n
            stack.extend(reversed(elements))  # keep the datagram's order
        else:
            out.append(_message(data, pos, end))
            if len(out) > MAX_MESSAGES:
                raise DecodeError(f"more than {MAX_MESSAGES} OSC messages in one datagram")
    return out
