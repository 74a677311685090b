"""The ControlRig model and its loader (DESIGN.md §3, specs/mhx-face-panel.md §1–§5).

Rig *channels* are named ``<control>.<axis>`` for the free axes of each control, ``<property>``
for scalar properties and ``<bone>.<component>`` for bone channels. Their order is fixed by the
file: every control's free axes (x before y before z) in control order, then the properties, then
the bone channels. Arrays of rig values use this order as their columns.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator

from facecast.errors import RigError
from facecast.models import Finite, FrozenModel, Name, Text, validate
from facecast.textfiles import builtin_ids, builtin_or_file, check_format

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


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    if value[0] > value[1]:
        raise ValueError(f"min {value[0]} is above max {value[1]}")
    return value


#: ``[min, max]``, finite, min ≤ max
Range = Annotated[tuple[Finite, Finite], AfterValidator(_ordered)]


class _Open(FrozenModel):
    """A rig file's entries keep the fields facecast does not interpret (notes, provenance)."""

    model_config = ConfigDict(frozen=True, extra="allow")


class _ControlModel(_Open):
    name: Name
    axes: dict[Text, Range]

    @field_validator("axes")
    @classmethod
    def _some(cls, axes: dict) -> dict:
        if not axes:
            raise ValueError("must map at least one free axis to [min, max]")
        if any(a not in AXES for a in axes):
            raise ValueError(f"axes are x, y, z; got {list(axes)}")
        return axes


class _PropertyModel(_Open):
    name: Name
    min: Finite
    max: Finite
    default: Finite | None = None  # checked against min and max in _parse, given or implied


class _ChannelModel(_Open):
    min: Finite | None = None
    max: Finite | None = None
    default: Finite | None = None


class _BoneModel(_Open):
    name: Name
    channels: Annotated[dict[Text, _ChannelModel], Field(min_length=1)]


class _DriverModel(_Open):
    channel: Text
    shape: Name
    k: Finite
    range: Range = (0.0, 1.0)


class _RigFile(_Open):
    format: Text
    version: int
    id: Name
    description: Text = ""
    controls: tuple[_ControlModel, ...] = ()
    properties: tuple[_PropertyModel, ...] = ()
    bones: tuple[_BoneModel, ...] = ()
    drivers: tuple[_DriverModel, ...] = ()


def _extra(model: BaseModel) -> dict[str, Any]:
    return dict(model.model_extra or {})


def _parse(data: Any, path: str) -> ControlRig:
    check_format(data, path, FORMAT, VERSION, RigError, "rig file")
    doc = validate(_RigFile, data, path, RigError)
    controls = tuple(
        Control(c.name, {a: c.axes[a] for a in AXES if a in c.axes}, _extra(c))
        for c in doc.controls
    )
    properties = []
    for i, p in enumerate(doc.properties):
        default = p.default if p.default is not None else (p.min if p.min > 0 else 0.0)
        if not p.min <= default <= p.max:
            raise _fail(path, f"properties[{i}].default",
                        f"default {default} is outside [{p.min}, {p.max}]")  # fmt: skip
        properties.append(Property(p.name, p.min, p.max, default, _extra(p)))
    bones = tuple(
        Bone(b.name, {ch: spec.model_dump(exclude_none=True) for ch, spec in b.channels.items()},
             _extra(b))
        for b in doc.bones
    )  # fmt: skip
    seen: set[str] = set()
    for name in [c.name for c in controls] + [p.name for p in properties]:
        if name in seen:
            raise _fail(path, "controls", f"name {name!r} is used twice")
        seen.add(name)
    meta = {k: v for k, v in data.items() if k not in ("controls", "properties", "bones")}
    rig = ControlRig(doc.id, doc.description, controls, tuple(properties), bones, (), meta)
    if len(set(rig.channels)) != len(rig.channels):
        raise _fail(path, "bones", "two rig channels share a name")
    for i, d in enumerate(doc.drivers):
        if d.channel not in rig.index:
            raise _fail(path, f"drivers[{i}].channel", f"unknown rig channel {d.channel!r}")
    drivers = tuple(
        Driver(d.channel, d.shape, d.k, d.range[0], d.range[1], _extra(d)) for d in doc.drivers
    )
    return dataclasses.replace(rig, drivers=drivers)  # a new rig: frozen means frozen


def rig_ids() -> tuple[str, ...]:
    """Ids of the rigs shipped with facecast."""
    return builtin_ids("facecast.rig", "data")


def load_rig(rig: str | os.PathLike) -> ControlRig:
    """Load a shipped rig by id (``"mhx-panel"``) or a rig definition file by path.

    Raises
    ------
    RigError
        The file is missing, not JSON, or fails validation; the message names file and field.
    """
    data, shown = builtin_or_file(rig, "facecast.rig", "data", "rig", RigError, "built-in rigs")
    return _parse(data, shown)
