"""The ControlRig model and its loader (DESIGN.md §3, specs/mhx-face-panel.md §1–§5).

Rig *channels* are named ``<control>.<axis>`` for the free axes of each control, ``<property>``
for scalar properties and ``<bone>.<component>`` for bone channels. Their order is fixed by the
file: every control's free axes (x before y before z) in control order, then the properties, then
the bone channels. Arrays of rig values use this order as their columns.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from typing import Any

import numpy as np

from facecast.errors import RigError
from facecast.textfiles import check_format, read_json

__all__ = ["Bone", "Control", "ControlRig", "Driver", "Property", "load_rig", "rig_ids"]

AXES = ("x", "y", "z")
FORMAT = "facecast.rig"
VERSION = 1


@dataclass(frozen=True)
class Control:
    """A face-board control; only ``axes`` are free, every other local axis is locked at 0."""

    name: str
    axes: dict[str, tuple[float, float]]
    info: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Property:
    """A scalar rig property (e.g. ``mouth_retraction`` in [0, 1])."""

    name: str
    min: float
    max: float
    default: float = 0.0
    info: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Bone:
    """A bone whose named channels the rig exposes (jaw rotation, head quaternion, eye angles)."""

    name: str
    channels: dict[str, dict[str, Any]]
    info: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Driver:
    """``shape weight = clamp(k · channel value, min, max)`` (MHX convention, mhx-face-panel §3)."""

    channel: str
    shape: str
    k: float
    min: float
    max: float
    info: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True, eq=False)
class ControlRig:
    """A facial control rig loaded from a rig definition file."""

    id: str
    description: str
    controls: tuple[Control, ...]
    properties: tuple[Property, ...]
    bones: tuple[Bone, ...]
    drivers: tuple[Driver, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    @cached_property
    def channels(self) -> tuple[str, ...]:
        """All rig channel names, in column order."""
        names = [f"{c.name}.{a}" for c in self.controls for a in c.axes]
        names += [p.name for p in self.properties]
        names += [f"{b.name}.{ch}" for b in self.bones for ch in b.channels]
        return tuple(names)

    @cached_property
    def index(self) -> dict[str, int]:
        """Column of each rig channel."""
        return {n: i for i, n in enumerate(self.channels)}

    @cached_property
    def n_control_channels(self) -> int:
        """Number of control-axis channels; they are the first columns."""
        return sum(len(c.axes) for c in self.controls)

    @cached_property
    def control_index(self) -> dict[str, int]:
        """Position of each control in ``controls``."""
        return {c.name: i for i, c in enumerate(self.controls)}

    @cached_property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(C,) float64 lower and upper limits of every channel (±inf where unbounded)."""
        lo, hi = [], []
        for c in self.controls:
            for a_lo, a_hi in c.axes.values():
                lo.append(a_lo)
                hi.append(a_hi)
        for p in self.properties:
            lo.append(p.min)
            hi.append(p.max)
        for b in self.bones:
            for spec in b.channels.values():
                lo.append(spec.get("min", -math.inf))
                hi.append(spec.get("max", math.inf))
        return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)

    @cached_property
    def neutral(self) -> np.ndarray:
        """(C,) float64 rest pose: controls at 0, properties and bone channels at their defaults."""
        values = [0.0] * self.n_control_channels
        values += [p.default for p in self.properties]
        values += [float(s.get("default", 0.0)) for b in self.bones for s in b.channels.values()]
        return np.array(values, dtype=np.float64)


def _fail(path: str, field_: str, message: str) -> RigError:
    return RigError(message, file=path, column=field_)


def _list(data: dict, key: str, path: str) -> list:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise _fail(path, key, "must be a list")
    return value


def _num(path: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(path, where, f"must be a finite number, got {value!r}")
    return float(value)


def _range(path: str, where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise _fail(path, where, f"must be [min, max], got {value!r}")
    lo, hi = _num(path, where, value[0]), _num(path, where, value[1])
    if lo > hi:
        raise _fail(path, where, f"min {lo} is above max {hi}")
    return lo, hi


def _parse(data: Any, path: str) -> ControlRig:
    check_format(data, path, FORMAT, VERSION, RigError, "rig file")
    rid = data.get("id")
    if not isinstance(rid, str) or not rid:
        raise _fail(path, "id", "must be a non-empty string")
    controls = []
    for i, c in enumerate(_list(data, "controls", path)):
        where = f"controls[{i}]"
        name = c.get("name") if isinstance(c, dict) else None
        if not isinstance(name, str) or not name:
            raise _fail(path, f"{where}.name", "must be a non-empty string")
        axes_raw = c.get("axes")
        if not isinstance(axes_raw, dict) or not axes_raw:
            raise _fail(path, f"{where}.axes", "must map at least one free axis to [min, max]")
        if any(a not in AXES for a in axes_raw):
            raise _fail(path, f"{where}.axes", f"axes are x, y, z; got {list(axes_raw)}")
        axes = {a: _range(path, f"{where}.axes.{a}", axes_raw[a]) for a in AXES if a in axes_raw}
        info = {k: v for k, v in c.items() if k not in ("name", "axes")}
        controls.append(Control(name, axes, info))
    properties = []
    for i, p in enumerate(_list(data, "properties", path)):
        where = f"properties[{i}]"
        if not isinstance(p, dict) or not isinstance(p.get("name"), str):
            raise _fail(path, f"{where}.name", "must be a non-empty string")
        lo = _num(path, f"{where}.min", p.get("min"))
        hi = _num(path, f"{where}.max", p.get("max"))
        default = _num(path, f"{where}.default", p.get("default", lo if lo > 0 else 0.0))
        if not lo <= default <= hi:
            raise _fail(path, f"{where}.default", f"default {default} is outside [{lo}, {hi}]")
        info = {k: v for k, v in p.items() if k not in ("name", "min", "max", "default")}
        properties.append(Property(p["name"], lo, hi, default, info))
    bones = []
    for i, b in enumerate(_list(data, "bones", path)):
        where = f"bones[{i}]"
        if not isinstance(b, dict) or not isinstance(b.get("name"), str):
            raise _fail(path, f"{where}.name", "must be a non-empty string")
        chans = b.get("channels")
        if not isinstance(chans, dict) or not chans:
            raise _fail(path, f"{where}.channels", "must name at least one channel")
        for ch, spec in chans.items():
            if not isinstance(spec, dict):
                raise _fail(path, f"{where}.channels.{ch}", "must be an object")
            for key in ("min", "max", "default"):
                if key in spec:
                    _num(path, f"{where}.channels.{ch}.{key}", spec[key])
        info = {k: v for k, v in b.items() if k not in ("name", "channels")}
        bones.append(Bone(b["name"], dict(chans), info))
    rig = ControlRig(
        id=rid,
        description=str(data.get("description", "")),
        controls=tuple(controls),
        properties=tuple(properties),
        bones=tuple(bones),
        drivers=(),
        meta={k: v for k, v in data.items() if k not in ("controls", "properties", "bones")},
    )
    seen: set[str] = set()
    for name in [c.name for c in controls] + [p.name for p in properties]:
        if name in seen:
            raise _fail(path, "controls", f"name {name!r} is used twice")
        seen.add(name)
    if len(set(rig.channels)) != len(rig.channels):
        raise _fail(path, "bones", "two rig channels share a name")
    drivers = []
    for i, d in enumerate(_list(data, "drivers", path)):
        where = f"drivers[{i}]"
        if not isinstance(d, dict) or d.get("channel") not in rig.index:
            got = d.get("channel") if isinstance(d, dict) else d
            raise _fail(path, f"{where}.channel", f"unknown rig channel {got!r}")
        if not isinstance(d.get("shape"), str) or not d["shape"]:
            raise _fail(path, f"{where}.shape", "must name a shape")
        lo, hi = _range(path, f"{where}.range", d.get("range", [0.0, 1.0]))
        info = {k: v for k, v in d.items() if k not in ("channel", "shape", "k", "range")}
        drivers.append(
            Driver(d["channel"], d["shape"], _num(path, f"{where}.k", d.get("k")), lo, hi, info)
        )
    return dataclasses.replace(rig, drivers=tuple(drivers))  # a new rig: frozen means frozen


def rig_ids() -> tuple[str, ...]:
    """Ids of the rigs shipped with facecast."""
    folder = resources.files("facecast.rig").joinpath("data")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json")))


def load_rig(rig: str | os.PathLike) -> ControlRig:
    """Load a shipped rig by id (``"mhx-panel"``) or a rig definition file by path.

    Raises
    ------
    RigError
        The file is missing, not JSON, or fails validation; the message names file and field.
    """
    text_path = os.fspath(rig)
    if text_path in rig_ids():
        res = resources.files("facecast.rig").joinpath("data", f"{text_path}.json")
        text, shown = res.read_text("utf-8"), f"{text_path} (built-in rig)"
        return _parse(json.loads(text), shown)
    missing = f"no such rig (built-in rigs: {', '.join(rig_ids())})"
    return _parse(read_json(text_path, RigError, missing), text_path)
