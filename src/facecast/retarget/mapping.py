"""The mapping file format: matrix entries plus the paper's post-processing steps, as data.

A mapping sends tracker channels to rig channels (paper §4): each entry gives, for one source
channel at weight 1.0, the offset it adds to one control (``x, y, z`` in panel units). The steps say
what happens after the sum; each is switchable and recorded in the file. Format reference:
``docs/formats.md``. Presets ship in ``facecast/retarget/presets/<id>.json``.
"""

from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from facecast.channels import get_schema, schema_ids
from facecast.errors import MappingError
from facecast.textfiles import check_format, read_json, write_atomic

__all__ = ["DEFAULT_MAPPING", "DEFAULT_STEPS", "Entry", "Mapping", "load_mapping", "mapping_ids"]

#: The mapping used wherever none is named (the core, every CLI command, the extension), chosen
#: by the judge's measured figures (README, "The judge").
DEFAULT_MAPPING = "paper-fit"

FORMAT = "facecast.mapping"
VERSION = 1

#: Steps and their defaults, in the order the retargeter applies them (docs/formats.md).
DEFAULT_STEPS: dict[str, Any] = {
    "input_clamp": {"enabled": True, "min": 0.0, "max": 1.0},
    "hold_untracked": {"enabled": True},
    "log_compression": {"enabled": True, "base": 3.5},
    "range_gain": {"enabled": False, "gain": 2.0, "controls": [], "note": ""},
    "derived": [],
    "limits": {"enabled": True},
    "extra_clamps": [],
    "bone_linear": [],
    "head": {"enabled": True, "bone": "head", "axis_signs": [1.0, 1.0, 1.0]},
    "gaze": {
        "enabled": True,
        "bones": ["eye_L", "eye_R"],
        "source_eye": "each",
        "pitch_sign": 1.0,
        "yaw_sign": 1.0,
    },
}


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
    steps: dict[str, Any]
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
        out["steps"] = copy.deepcopy(self.steps)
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


def _fail(path: str, where: str, message: str) -> MappingError:
    return MappingError(message, file=path, column=where)


def _number(path: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(path, where, f"must be a finite number, got {value!r}")
    return float(value)


def _flag(path: str, where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise _fail(path, where, f"must be true or false, got {value!r}")
    return value


def _steps(raw: Any, path: str) -> dict[str, Any]:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise _fail(path, "steps", "must be an object")
    unknown = sorted(set(raw) - set(DEFAULT_STEPS))
    if unknown:
        raise _fail(
            path, f"steps.{unknown[0]}", f"unknown step (known: {', '.join(DEFAULT_STEPS)})"
        )
    steps = copy.deepcopy(DEFAULT_STEPS)
    for name, default in DEFAULT_STEPS.items():
        if name not in raw:
            continue
        value = raw[name]
        where = f"steps.{name}"
        if isinstance(default, list):
            if not isinstance(value, list):
                raise _fail(path, where, "must be a list")
            steps[name] = value
            continue
        if not isinstance(value, dict):
            raise _fail(path, where, "must be an object")
        bad = sorted(set(value) - set(default))
        if bad:
            raise _fail(path, f"{where}.{bad[0]}", f"unknown field (known: {', '.join(default)})")
        steps[name].update(value)
    for name, value in steps.items():
        where = f"steps.{name}"
        if isinstance(value, dict):
            _flag(path, f"{where}.enabled", value["enabled"])
    s = steps
    lo = _number(path, "steps.input_clamp.min", s["input_clamp"]["min"])
    hi = _number(path, "steps.input_clamp.max", s["input_clamp"]["max"])
    if lo > hi:
        raise _fail(path, "steps.input_clamp", f"min {lo} is above max {hi}")
    base = _number(path, "steps.log_compression.base", s["log_compression"]["base"])
    if base <= 1.0:
        raise _fail(path, "steps.log_compression.base", f"must be above 1, got {base}")
    rg = s["range_gain"]
    gain = _number(path, "steps.range_gain.gain", rg["gain"])
    if gain <= 0:
        raise _fail(path, "steps.range_gain.gain", f"must be above 0, got {gain}")
    if not isinstance(rg["controls"], list) or not all(isinstance(c, str) for c in rg["controls"]):
        raise _fail(path, "steps.range_gain.controls", "must list control names")
    if not isinstance(rg["note"], str):
        raise _fail(path, "steps.range_gain.note", "must be text")
    for i, d in enumerate(s["derived"]):
        where = f"steps.derived[{i}]"
        if not isinstance(d, dict) or set(d) - {"property", "gain", "mean_of"}:
            raise _fail(path, where, "must be {property, gain, mean_of}")
        if not isinstance(d.get("property"), str):
            raise _fail(path, f"{where}.property", "must name a rig property")
        _number(path, f"{where}.gain", d.get("gain"))
        if not isinstance(d.get("mean_of"), list) or not d["mean_of"]:
            raise _fail(path, f"{where}.mean_of", "must list control channels")
    for i, c in enumerate(s["extra_clamps"]):
        where = f"steps.extra_clamps[{i}]"
        if not isinstance(c, dict) or set(c) - {"channel", "min", "max", "enabled", "note"}:
            raise _fail(path, where, "must be {channel, min, max, enabled, note}")
        _flag(path, f"{where}.enabled", c.get("enabled", True))
        for key in ("min", "max"):
            if key in c:
                _number(path, f"{where}.{key}", c[key])
    for i, b in enumerate(s["bone_linear"]):
        where = f"steps.bone_linear[{i}]"
        if not isinstance(b, dict) or not isinstance(b.get("channel"), str):
            raise _fail(path, f"{where}.channel", "must name a rig bone channel")
        terms = b.get("terms")
        if not isinstance(terms, dict) or not terms:
            raise _fail(path, f"{where}.terms", "must map source channels to gains")
        for src, gain in terms.items():
            _number(path, f"{where}.terms.{src}", gain)
    signs = s["head"]["axis_signs"]
    if not isinstance(signs, list) or len(signs) != 3:
        raise _fail(path, "steps.head.axis_signs", "must be three numbers (x, y, z)")
    for i, v in enumerate(signs):
        _number(path, f"steps.head.axis_signs[{i}]", v)
    g = s["gaze"]
    if g["source_eye"] not in ("each", "left", "right"):
        raise _fail(path, "steps.gaze.source_eye", "must be each, left or right")
    if not isinstance(g["bones"], list) or len(g["bones"]) != 2:
        raise _fail(path, "steps.gaze.bones", "must name the left and the right eye bone")
    _number(path, "steps.gaze.pitch_sign", g["pitch_sign"])
    _number(path, "steps.gaze.yaw_sign", g["yaw_sign"])
    return steps


def parse_mapping(data: Any, path: str) -> Mapping:
    """Validate a mapping given as parsed JSON; ``path`` names it in errors."""
    check_format(data, path, FORMAT, VERSION, MappingError, "mapping file")
    mid = data.get("id")
    if not isinstance(mid, str) or not mid:
        raise _fail(path, "id", "must be a non-empty string")
    sid = data.get("source_schema")
    if sid not in schema_ids():
        raise _fail(
            path, "source_schema", f"unknown schema {sid!r} (known: {', '.join(schema_ids())})"
        )
    space = get_schema(sid).name_space
    names = {
        c for s in schema_ids() if get_schema(s).name_space == space for c in get_schema(s).channels
    }
    rig = data.get("rig")
    if not isinstance(rig, str) or not rig:
        raise _fail(path, "rig", "must name a rig (id or file)")
    raw_entries = data.get("entries")
    if not isinstance(raw_entries, list):
        raise _fail(path, "entries", "must be a list")
    entries = []
    for i, e in enumerate(raw_entries):
        where = f"entries[{i}]"
        if not isinstance(e, dict):
            raise _fail(path, where, "must be {source, control, offset}")
        if e.get("source") not in names:
            raise _fail(path, f"{where}.source", f"{e.get('source')!r} is not a {space} channel")
        if not isinstance(e.get("control"), str):
            raise _fail(path, f"{where}.control", "must name a rig control")
        off = e.get("offset")
        if not isinstance(off, list) or len(off) != 3:
            raise _fail(path, f"{where}.offset", "must be [x, y, z]")
        offset = tuple(_number(path, f"{where}.offset", v) for v in off)
        entries.append(Entry(e["source"], e["control"], offset))  # type: ignore[arg-type]
    steps = _steps(data.get("steps"), path)
    for i, b in enumerate(steps["bone_linear"]):
        for src in b["terms"]:
            if src not in names:
                raise _fail(
                    path, f"steps.bone_linear[{i}].terms", f"{src!r} is not a {space} channel"
                )
    meta = {
        k: v
        for k, v in data.items()
        if k not in ("format", "version", "id", "source_schema", "rig", "entries", "steps")
    }
    return Mapping(mid, sid, rig, tuple(entries), steps, meta)


def mapping_ids() -> tuple[str, ...]:
    """Ids of the mapping presets shipped with facecast."""
    folder = resources.files("facecast.retarget").joinpath("presets")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json")))


def load_mapping(mapping: str | os.PathLike) -> Mapping:
    """Load a preset by id (``"paper"``) or a mapping file by path.

    Raises
    ------
    MappingError
        The file is missing, not JSON, or fails validation; the message names file and field.
    """
    name = os.fspath(mapping)
    if name in mapping_ids():
        text = resources.files("facecast.retarget").joinpath("presets", f"{name}.json")
        return parse_mapping(json.loads(text.read_text("utf-8")), f"{name} (built-in mapping)")
    missing = f"no such mapping (presets: {', '.join(mapping_ids())})"
    return parse_mapping(read_json(name, MappingError, missing), name)
