"""The mapping file format: matrix entries plus the paper's post-processing steps, as data.

A mapping sends tracker channels to rig channels (paper §4): each entry gives, for one source
channel at weight 1.0, the offset it adds to one control (``x, y, z`` in panel units). The steps say
what happens after the sum; each is switchable and recorded in the file. Format reference:
``docs/formats.md``. Presets ship in ``facecast/retarget/presets/<id>.json``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any

from pydantic import ConfigDict

from facecast.channels import get_schema, schema_ids
from facecast.errors import MappingError
from facecast.models import Finite, FrozenModel, Name, Text, validate
from facecast.retarget.steps import Steps
from facecast.textfiles import builtin_ids, builtin_or_file, check_format, write_atomic

__all__ = ["DEFAULT_MAPPING", "Entry", "Mapping", "Steps", "load_mapping", "mapping_ids"]

#: The mapping used wherever none is named (the core, every CLI command, the extension), chosen
#: by the judge's measured figures (README, "The judge").
DEFAULT_MAPPING = "paper-fit"

FORMAT = "facecast.mapping"
VERSION = 1


@dataclass(frozen=True)
class Entry:
    """One matrix entry: ``source`` at weight 1.0 moves ``control`` by ``offset`` (x, y, z)."""

    source: str
    control: str
    offset: tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class Mapping:
    """A validated mapping (see module docstring)."""

    id: str
    source_schema: str
    rig: str
    entries: tuple[Entry, ...]
    steps: Steps = field(default_factory=Steps)
    meta: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The mapping as a JSON-ready dict in the file format."""
        out = {"format": FORMAT, "version": VERSION, "id": self.id}
        out.update({k: v for k, v in self.meta.items() if k not in out})
        out["source_schema"] = self.source_schema
        out["rig"] = self.rig
        out["entries"] = [
            {"source": e.source, "control": e.control, "offset": list(e.offset)}
            for e in self.entries
        ]
        out["steps"] = self.steps.to_dict()
        return out

    def save(self, path: str | os.PathLike) -> None:
        """Write the mapping file atomically (a temporary file renamed into place)."""
        write_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n", MappingError)

    def rows(self) -> dict[str, list[Entry]]:
        """Entries grouped by source channel, in file order."""
        out: dict[str, list[Entry]] = {}
        for e in self.entries:
            out.setdefault(e.source, []).append(e)
        return out


class _EntryModel(FrozenModel):
    source: Text
    control: Text
    offset: tuple[Finite, Finite, Finite]


class _MappingFile(FrozenModel):
    """The file's shape; the fields a mapping does not interpret (description, provenance,
    notes, ...) are kept as its ``meta``."""

    model_config = ConfigDict(frozen=True, extra="allow")

    format: Text
    version: int
    id: Name
    source_schema: Text
    rig: Name
    entries: tuple[_EntryModel, ...]
    steps: Steps | None = None


def _fail(path: str, where: str, message: str) -> MappingError:
    return MappingError(message, file=path, column=where)


def parse_mapping(data: Any, path: str) -> Mapping:
    """Validate a mapping given as parsed JSON; ``path`` names it in errors."""
    check_format(data, path, FORMAT, VERSION, MappingError, "mapping file")
    doc = validate(_MappingFile, data, path, MappingError)
    sid = doc.source_schema
    if sid not in schema_ids():
        raise _fail(
            path, "source_schema", f"unknown schema {sid!r} (known: {', '.join(schema_ids())})"
        )
    space = get_schema(sid).name_space
    names = {
        c for s in schema_ids() if get_schema(s).name_space == space for c in get_schema(s).channels
    }
    for i, e in enumerate(doc.entries):
        if e.source not in names:
            raise _fail(path, f"entries[{i}].source", f"{e.source!r} is not a {space} channel")
    steps = doc.steps or Steps()
    for i, b in enumerate(steps.bone_linear):
        for src in b.terms:
            if src not in names:
                raise _fail(
                    path, f"steps.bone_linear[{i}].terms", f"{src!r} is not a {space} channel"
                )
    entries = tuple(Entry(e.source, e.control, e.offset) for e in doc.entries)
    meta = {
        k: v
        for k, v in data.items()
        if k not in ("format", "version", "id", "source_schema", "rig", "entries", "steps")
    }
    return Mapping(doc.id, sid, doc.rig, entries, steps, meta)


def mapping_ids() -> tuple[str, ...]:
    """Ids of the mapping presets shipped with facecast."""
    return builtin_ids("facecast.retarget", "presets")


def load_mapping(mapping: str | os.PathLike) -> Mapping:
    """Load a preset by id (``"paper"``) or a mapping file by path.

    Raises
    ------
    MappingError
        The file is missing, not JSON, or fails validation; the message names file and field.
    """
    data, shown = builtin_or_file(
        mapping, "facecast.retarget", "presets", "mapping", MappingError, "presets"
    )
    return parse_mapping(data, shown)
