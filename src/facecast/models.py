"""Typed data files: the base of facecast's frozen models and the one place their validation
errors become facecast errors.

The data files (mappings and their steps, rigs, study designs, a take's layers, clip metadata)
are pydantic 2 models: frozen, closed (an unknown field is an error) unless a model says it keeps
extra fields, and strict in their scalars through :data:`Finite`, :data:`Flag` and :data:`Text`
(``"yes"`` is no boolean, ``true`` and ``"1.5"`` are no numbers; a JSON list is a tuple).

pydantic was chosen over msgspec because its errors carry the full location of the bad value
(``steps.gaze.bones``, ``entries[3].offset[1]``), which is what a user needs to find it; because
it validates plain Python data already parsed (JSON, a take's metadata, an API call) the same
way; and because it already comes with facecast's dependencies (Typer). msgspec is faster at
decoding JSON bytes, which these small files do not need.

:func:`validate` parses and turns the first error into one line naming the file and the field.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Strict, ValidationError

from facecast.errors import DataFileError, FacecastError

__all__ = ["Finite", "Flag", "FrozenModel", "Name", "Text", "field_path", "validate"]

M = TypeVar("M", bound=BaseModel)


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"must be a finite number, got {value!r}")
    return value


#: a finite number (an integer is accepted and becomes a float; a boolean is not a number)
Finite = Annotated[float, Strict(), AfterValidator(_finite)]
#: true or false, nothing else
Flag = Annotated[bool, Strict()]
#: a string, nothing else
Text = Annotated[str, Strict()]


def _non_empty(value: str) -> str:
    if not value:
        raise ValueError("must be a non-empty string")
    return value


#: a string with at least one character
Name = Annotated[str, Strict(), AfterValidator(_non_empty)]


class FrozenModel(BaseModel):
    """A data-file model: immutable, unknown fields rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid")


def field_path(loc: tuple) -> str:
    """A pydantic error location as a field path: ``("steps", "derived", 0, "gain")`` →
    ``steps.derived[0].gain`` (tagged-union and wrapper steps left out)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and not part.startswith(("function-", "tagged-union")):
            out += f".{part}" if out else part
    return out or "(top level)"


_MESSAGES = {
    "extra_forbidden": "unknown field",
    "missing": "is required",
    "bool_type": "must be true or false",
    "string_type": "must be text",
    "list_type": "must be a list",
    "tuple_type": "must be a list",
    "dict_type": "must be an object",
    "model_type": "must be an object",
    "float_type": "must be a number",
    "int_type": "must be a whole number",
}


def _message(err: dict) -> str:
    kind = err["type"]
    got = err.get("input")
    if kind == "missing" and err["loc"] and isinstance(err["loc"][-1], int):
        return "has too few items"  # a fixed-length list (x, y, z): the path names the list
    shown = "" if kind == "missing" else f", got {got!r}"[:80]
    if kind == "value_error":  # our own validators: their message is already the sentence
        return str(err["ctx"]["error"])
    if kind in _MESSAGES:
        return _MESSAGES[kind] + shown
    if kind == "too_short":
        return f"must have at least {err['ctx']['min_length']} item(s){shown}"
    if kind == "too_long":
        return f"must have at most {err['ctx']['max_length']} item(s){shown}"
    if kind in ("literal_error", "enum"):
        return f"must be {err['ctx']['expected']}{shown}"
    if kind.startswith(("greater_than", "less_than")):
        return f"{err['msg'].lower().replace('input should be', 'must be')}{shown}"
    return err["msg"] + shown


def validate(
    model: type[M],
    data: Any,
    file: str | None,
    error: type[FacecastError] = DataFileError,
    prefix: str = "",
    context: dict | None = None,
) -> M:
    """``data`` (parsed JSON or Python values) as a ``model``; the first error raised as one line
    of ``error`` naming ``file`` and the field path (after ``prefix``)."""
    try:
        return model.model_validate(data, context=context)
    except ValidationError as e:
        first = e.errors(include_url=False)[0]
        if first["type"] == "missing" and first["loc"] and isinstance(first["loc"][-1], int):
            first = {**first, "loc": first["loc"][:-1]}
        where = field_path(tuple(prefix.split(".")) + tuple(first["loc"]) if prefix
                           else tuple(first["loc"]))  # fmt: skip
        raise error(_message(first), file=file, column=where) from None
