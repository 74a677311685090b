"""Reading facecast's zip archives (``.fctake``, ``.fcclip``) with every size checked first.

An archive is user input: a member may declare a size it does not hold, hold far more than it
declares (a zip bomb), be damaged inside its deflate stream, or be an ``.npy`` whose header claims
terabytes. :func:`read_member` reads at most :data:`MAX_MEMBER` bytes of a member, whatever it
declares; :func:`read_npy` parses the ``.npy`` header itself and requires the data to be exactly as
long as the header says before any array is made; :func:`read_json_member` parses a JSON member as
an object. Every failure is the caller's error class, naming the file and the member.
"""

from __future__ import annotations

import ast
import io
import struct
import zipfile
import zlib

import numpy as np

from facecast.errors import FacecastError
from facecast.textfiles import parse_json

__all__ = ["MAX_MEMBER", "open_archive", "read_json_member", "read_member", "read_npy"]

MAX_MEMBER = 256 << 20  # bytes: an hour of 61 channels at 60 fps is 53 MB, 256 MiB ~ 4.8 hours
_DAMAGE = (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError,
           ValueError, struct.error)  # fmt: skip


def open_archive(
    source, shown: str, error: type[FacecastError], what: str = "archive"
) -> zipfile.ZipFile:
    """The zip archive ``source`` (a path or a binary file object); ``what`` names it in errors.
    An archive whose members declare more than :data:`MAX_MEMBER` bytes in all is refused before
    anything is unpacked."""
    try:
        z = zipfile.ZipFile(source)
    except FileNotFoundError:
        raise error("no such file", file=shown) from None
    except _DAMAGE as e:
        raise error(f"not a readable {what}: {e}", file=shown) from e
    total = sum(i.file_size for i in z.infolist())
    if total > MAX_MEMBER:
        z.close()
        raise error(f"unpacks to {total} bytes (at most {MAX_MEMBER}): not a {what}", file=shown)
    return z


def read_member(
    z: zipfile.ZipFile, name: str, shown: str, error: type[FacecastError],
    limit: int = MAX_MEMBER,
) -> bytes:  # fmt: skip
    """The bytes of member ``name``, reading no more than ``limit`` of them."""
    try:
        info = z.getinfo(name)
    except KeyError:
        raise error(f"the archive has no {name!r}", file=shown) from None
    if info.file_size > limit:
        raise error(f"{name!r} declares {info.file_size} bytes (at most {limit})", file=shown)
    try:
        with z.open(info) as f:
            data = f.read(limit + 1)
    except _DAMAGE as e:
        raise error(f"{name!r} is damaged: {e}", file=shown) from e
    if len(data) > limit:
        raise error(f"{name!r} holds more than {limit} bytes", file=shown)
    return data


def read_json_member(z: zipfile.ZipFile, name: str, shown: str, error: type[FacecastError]) -> dict:
    """Member ``name`` parsed as a JSON object."""
    doc = parse_json(read_member(z, name, shown, error, 64 << 20), f"{shown} ({name})", error)
    if not isinstance(doc, dict):
        raise error(f"{name!r} is not a JSON object", file=shown)
    return doc


def _npy_header(buf: io.BytesIO) -> tuple[np.dtype, tuple[int, ...], bool]:
    major, _minor = np.lib.format.read_magic(buf)
    if major == 1:
        (n,) = struct.unpack("<H", buf.read(2))
    elif major in (2, 3):
        (n,) = struct.unpack("<I", buf.read(4))
    else:
        raise ValueError(f"npy version {major}")
    if n > 65536:
        raise ValueError("npy header too long")
    head = ast.literal_eval(buf.read(n).decode("latin-1"))
    if not isinstance(head, dict) or set(head) != {"descr", "fortran_order", "shape"}:
        raise ValueError("npy header is not descr, fortran_order and shape")
    shape = head["shape"]
    if not isinstance(shape, tuple) or not all(isinstance(d, int) and d >= 0 for d in shape):
        raise ValueError(f"npy shape {shape!r}")
    dtype = np.lib.format.descr_to_dtype(head["descr"])
    return dtype, shape, bool(head["fortran_order"])


def read_npy(z: zipfile.ZipFile, name: str, shown: str, error: type[FacecastError]) -> np.ndarray:
    """Member ``name`` as an array: no objects, and exactly the bytes its header declares."""
    data = read_member(z, name, shown, error)
    buf = io.BytesIO(data)
    try:
        dtype, shape, fortran = _npy_header(buf)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError, struct.error) as e:
        raise error(f"{name!r} is not an array file: {e}", file=shown) from None
    if dtype.hasobject:
        raise error(f"{name!r} holds Python objects, not numbers", file=shown)
    body = data[buf.tell() :]
    count = int(np.prod(shape, dtype=object))
    if count * dtype.itemsize != len(body):
        raise error(f"{name!r} declares {shape} of {dtype} but holds {len(body)} bytes", file=shown)
    arr = np.frombuffer(body, dtype=dtype, count=count)
    return arr.reshape(shape[::-1]).T.copy() if fortran else arr.reshape(shape).copy()
