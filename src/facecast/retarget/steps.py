"""A mapping's post-processing steps as typed, frozen models (paper §4; ``docs/formats.md``).

Each step validates itself (pydantic, through :mod:`facecast.models`: an error names the field
path, ``steps.gaze.source_eye``) and describes itself in one line (``facecast mapping show``);
:func:`facecast.retarget.engine.compile_plan` compiles them for a rig. :class:`Steps` holds them
in the order the retargeter applies them; a step missing from a file takes its default.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from facecast.models import Finite, Flag, FrozenModel, Text

__all__ = [
    "BoneLinear",
    "Derived",
    "ExtraClamp",
    "Gaze",
    "Head",
    "InputClamp",
    "LogCompression",
    "RangeGain",
    "Steps",
    "Toggle",
]


def _line(step: str, enabled: bool, what: str) -> dict[str, Any]:
    return {"step": step, "enabled": enabled, "what": what}


class Toggle(FrozenModel):
    """A step with nothing to set but whether it runs."""

    enabled: Flag = True


class InputClamp(FrozenModel):
    """Tracker weights clamped to ``[min, max]`` before the matrix."""

    enabled: Flag = True
    min: Finite = 0.0
    max: Finite = 1.0

    @model_validator(mode="after")
    def _ordered(self) -> InputClamp:
        if self.min > self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self

    def describe(self) -> list[dict[str, Any]]:
        return [
            _line("input_clamp", self.enabled, f"weights clamped to [{self.min:g}, {self.max:g}]")
        ]


class LogCompression(FrozenModel):
    """``d ← sign(d)·log_base(1 + |d|)`` per control component (the paper's compression)."""

    enabled: Flag = True
    base: Finite = 3.5

    @field_validator("base")
    @classmethod
    def _above_one(cls, base: float) -> float:
        if base <= 1.0:
            raise ValueError(f"must be above 1, got {base}")
        return base

    def describe(self) -> list[dict[str, Any]]:
        what = f"d <- sign(d) * log_{self.base:g}(1 + |d|) per component"
        return [_line("log_compression", self.enabled, what)]


class RangeGain(FrozenModel):
    """The named controls' offsets times ``gain``, after compression, before the limits."""

    enabled: Flag = False
    gain: Annotated[Finite, Field(gt=0)] = 2.0
    controls: tuple[Text, ...] = ()
    note: Text = ""

    def describe(self) -> list[dict[str, Any]]:
        names = ", ".join(self.controls) or "(no controls)"
        what = f"{names} x {self.gain:g}, after compression, before the limits"
        return [_line("range_gain", self.enabled, what)]


class Derived(FrozenModel):
    """A rig property driven by the mean of control channels, times ``gain``, clamped."""

    property: Text
    gain: Finite
    mean_of: Annotated[tuple[Text, ...], Field(min_length=1)]

    def describe(self) -> list[dict[str, Any]]:
        terms = " + ".join(self.mean_of)
        return [_line("derived", True, f"{self.property} = clamp({self.gain:g} * mean({terms}))")]


class ExtraClamp(FrozenModel):
    """One rig channel clamped to ``[min, max]`` (either bound may be left open)."""

    channel: Text
    min: Finite | None = None
    max: Finite | None = None
    enabled: Flag = True
    note: Text = ""

    def describe(self) -> list[dict[str, Any]]:
        lo = "-inf" if self.min is None else self.min
        hi = "inf" if self.max is None else self.max
        return [_line("extra_clamp", self.enabled, f"{self.channel} in [{lo}, {hi}]")]


class BoneLinear(FrozenModel):
    """A bone channel as a weighted sum of source channels (the jaw's rotation)."""

    channel: Text
    terms: Annotated[dict[Text, Finite], Field(min_length=1)]

    def describe(self) -> list[dict[str, Any]]:
        terms = " + ".join(f"{g:g}*{src}" for src, g in self.terms.items())
        return [_line("bone_linear", True, f"{self.channel} = {terms}")]


class Head(FrozenModel):
    """The tracker's head quaternion onto ``bone``, each axis times its sign."""

    enabled: Flag = True
    bone: Text = "head"
    axis_signs: tuple[Finite, Finite, Finite] = (1.0, 1.0, 1.0)

    def describe(self) -> list[dict[str, Any]]:
        signs = ", ".join(f"{v:+g}" for v in self.axis_signs)
        return [_line("head", self.enabled, f"{self.bone}.q = (w, x, y, z) * (1, {signs})")]


class Gaze(FrozenModel):
    """The tracker's eye angles onto the two eye bones."""

    enabled: Flag = True
    bones: tuple[Text, Text] = ("eye_L", "eye_R")
    source_eye: Literal["each", "left", "right"] = "each"
    pitch_sign: Finite = 1.0
    yaw_sign: Finite = 1.0

    def describe(self) -> list[dict[str, Any]]:
        what = (f"{'/'.join(self.bones)} pitch = {self.pitch_sign:+g}*pitch, "
                f"yaw = {self.yaw_sign:+g}*yaw, from the {self.source_eye} eye(s)")  # fmt: skip
        return [_line("gaze", self.enabled, what)]


class Steps(FrozenModel):
    """Every step, in the order the retargeter applies them."""

    input_clamp: InputClamp = InputClamp()
    hold_untracked: Toggle = Toggle()
    log_compression: LogCompression = LogCompression()
    range_gain: RangeGain = RangeGain()
    derived: tuple[Derived, ...] = ()
    limits: Toggle = Toggle()
    extra_clamps: tuple[ExtraClamp, ...] = ()
    bone_linear: tuple[BoneLinear, ...] = ()
    head: Head = Head()
    gaze: Gaze = Gaze()

    def describe(self) -> list[dict[str, Any]]:
        """Each step in application order: ``step``, ``enabled`` and a one-line ``what``."""
        out = []
        for name in type(self).model_fields:
            value = getattr(self, name)
            if name in ("hold_untracked", "limits"):
                what = {
                    "hold_untracked": "untracked frames hold the last tracked pose; neutral "
                    "before the first",
                    "limits": "every channel clamped to its rig limits",
                }[name]
                out.append(_line(name, value.enabled, what))
            else:
                for step in value if isinstance(value, tuple) else (value,):
                    out += step.describe()
        return out

    def to_dict(self) -> dict[str, Any]:
        """The steps as JSON data in the file format (an open clamp bound is left out)."""
        return self.model_dump(mode="json", exclude_none=True)
