"""Reading user files as text or JSON, and writing files atomically, with one-line errors that
name the file."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Any

from facecast.errors import FacecastError, InputFileError

__all__ = [
    "check_format",
    "csv_rows",
    "parse_json",
    "read_json",
    "read_text",
    "replacing",
    "write_atomic",
]


def read_text(
    path: str | os.PathLike,
    error: type[FacecastError] = InputFileError,
    missing: str = "no such file",
) -> str:
    """The file decoded as UTF-8 (a BOM is dropped).

    Raises
    ------
    FacecastError
        Of class ``error``: the file is missing (message ``missing``), is a folder, cannot be
        read, or is not UTF-8.
    """
    shown = os.fspath(path)
    p = Path(path)
    if not p.exists():
        raise error(missing, file=shown)
    if not p.is_file():
        raise error("not a file", file=shown)
    try:
        return p.read_bytes().decode("utf-8-sig")
    except OSError as e:
        raise error(f"cannot read: {e.strerror or e}", file=shown) from e
    except UnicodeDecodeError as e:
        raise error(f"not UTF-8 text (byte {e.start})", file=shown) from e


def read_json(
    path: str | os.PathLike,
    error: type[FacecastError] = InputFileError,
    missing: str = "no such file",
) -> Any:
    """The file parsed as JSON; errors as :func:`read_text`, plus invalid JSON."""
    return parse_json(read_text(path, error, missing), os.fspath(path), error)


def builtin_ids(package: str, folder: str) -> tuple[str, ...]:
    """The ids of the JSON files shipped in ``package``'s ``folder`` (rigs, mapping presets)."""
    files = resources.files(package).joinpath(folder)
    return tuple(sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".json")))


def builtin_or_file(
    name: str | os.PathLike,
    package: str,
    folder: str,
    what: str,
    error: type[FacecastError],
    listed: str = "built-in",
) -> tuple[Any, str]:
    """``(parsed JSON, how errors name it)`` of a shipped file by id (``"paper"`` → the
    ``paper.json`` in ``package/folder``) or of a file by path; a missing file lists the ids."""
    text = os.fspath(name)
    ids = builtin_ids(package, folder)
    if text in ids:
        raw = resources.files(package).joinpath(folder, f"{text}.json").read_text("utf-8")
        return json.loads(raw), f"{text} (built-in {what})"
    return read_json(text, error, f"no such {what} ({listed}: {', '.join(ids)})"), text


def parse_json(text: str | bytes, shown: str, error: type[FacecastError] = InputFileError) -> Any:
    """JSON text parsed; invalid, non-UTF-8 or absurdly nested JSON is ``error`` (``shown``)."""
    try:
        return json.loads(text)
    except ValueError as e:  # UnicodeDecodeError included
        raise error(f"not valid JSON: {e}", file=shown) from e
    except RecursionError:
        raise error("not valid JSON: nested too deeply", file=shown) from None


def csv_rows(
    text: str, shown: str, delimiter: str = ",", error: type[FacecastError] = InputFileError
) -> list[tuple[int, list[str]]]:
    """The non-blank rows of CSV text as (line number, cells); malformed CSV (an unclosed quote,
    a cell over the csv module's field limit) is ``error`` naming the file and line."""
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    try:
        return [(reader.line_num, r) for r in reader if any(c.strip() for c in r)]
    except csv.Error as e:
        raise error(f"malformed CSV: {e}", file=shown, row=reader.line_num + 1) from e


def check_format(
    data: Any, path: str, fmt: str, version: int, error: type[FacecastError], what: str
) -> dict:
    """Require a JSON object whose ``format`` is ``fmt`` and ``version`` is ``version``."""
    if not isinstance(data, dict):
        raise error(f"a {what} is a JSON object", file=path, column="(top level)")
    if data.get("format") != fmt:
        raise error(f"expected {fmt!r}, got {data.get('format')!r}", file=path, column="format")
    if data.get("version") != version:
        raise error(
            f"unsupported {what} version {data.get('version')!r}", file=path, column="version"
        )
    return data


def json_type(value: Any, kind: type | tuple, shown: str, field: str, error) -> Any:
    """``value`` when it is of ``kind`` (bool is no number), else ``error`` naming the field."""
    if isinstance(value, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        raise error(f"{field} has the wrong type (bool)", file=shown, column=field)
    if not isinstance(value, kind):
        raise error(f"{field} has the wrong type ({type(value).__name__})", file=shown,
                    column=field)  # fmt: skip
    return value


@contextmanager
def replacing(
    path: str | os.PathLike, error: type[FacecastError] = FacecastError
) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the block ends.

    If the block raises, the temporary file is removed and ``path`` is left untouched, so a
    reader never sees a half-written file.

    Raises
    ------
    FacecastError
        Of class ``error``: the output folder does not exist, or writing or renaming failed.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise error("the output folder does not exist", file=str(path))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as e:
        raise error(f"cannot write: {e.strerror or e}", file=str(path)) from e
    finally:
        tmp.unlink(missing_ok=True)


def write_atomic(
    path: str | os.PathLike, data: str | bytes, error: type[FacecastError] = FacecastError
) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` through :func:`replacing`."""
    with replacing(path, error) as tmp:
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
