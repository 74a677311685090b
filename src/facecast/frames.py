"""FrameBatch: a stretch of tracker frames as columnar arrays, frames first (DESIGN.md §3).

Live code uses the same type with one frame or a small chunk, so live and offline run the same
functions. Arrays are validated once, at construction.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from facecast.channels import Schema, get_schema
from facecast.errors import FrameError

__all__ = ["FrameBatch"]

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _as_array(name: str, value: Any, dtype: type, shape: tuple[int | None, ...]) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf" or (arr.dtype.kind == "b" and dtype is not np.bool_):
        raise FrameError(f"{name} must hold real numbers, not {arr.dtype}", column=name)
    if arr.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(arr.shape, shape, strict=True)
    ):
        want = "(" + ", ".join("F" if w is None else str(w) for w in shape) + ")"
        raise FrameError(f"{name} must have shape {want}, got {arr.shape}", column=name)
    if dtype is np.bool_:
        return arr.astype(np.bool_, copy=False)
    arr = np.ascontiguousarray(arr, dtype=dtype)
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        bad = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise FrameError(f"{name} has a non-finite value at frame {bad}", column=name)
    return arr


@dataclass(frozen=True, eq=False)
class FrameBatch:
    """Tracker frames, frames first.

    Attributes
    ----------
    time : (F,) float64
        Seconds since the start of the take (the source clock where the source sends one);
        non-decreasing.
    weights : (F, K) float32
        Channel values in ``schema`` order (blendshape weights, nominally in [0, 1]).
    schema : Schema
        The channel schema of ``weights``; a schema id is accepted and resolved.
    tracked : (F,) bool
        False where the tracker lost the face. Default all True.
    head_rotation : (F, 4) float64
        Head rotation quaternion (w, x, y, z) in the tracker frame (right-handed, +y up, +z from
        the face towards the camera, as FaceShift). Default identity.
    head_translation : (F, 3) float64
        Head translation in the tracker's units. Default zeros.
    eyes : (F, 4) float64
        Eye angles in degrees: left pitch, left yaw, right pitch, right yaw. Default zeros.
    source : mapping
        Free metadata about where the frames came from (tracker, device, file, ...).
    """

    time: np.ndarray
    weights: np.ndarray
    schema: Schema
    tracked: np.ndarray | None = None
    head_rotation: np.ndarray | None = None
    head_translation: np.ndarray | None = None
    eyes: np.ndarray | None = None
    source: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        schema = get_schema(self.schema)
        k = len(schema)
        time = _as_array("time", self.time, np.float64, (None,))
        n = time.shape[0]
        weights = _as_array("weights", self.weights, np.float32, (n, k))
        tracked = (
            np.ones(n, np.bool_)
            if self.tracked is None
            else _as_array("tracked", self.tracked, np.bool_, (n,))
        )
        head = (
            np.tile(_IDENTITY, (n, 1))
            if self.head_rotation is None
            else _as_array("head_rotation", self.head_rotation, np.float64, (n, 4))
        )
        trans = (
            np.zeros((n, 3))
            if self.head_translation is None
            else _as_array("head_translation", self.head_translation, np.float64, (n, 3))
        )
        eyes = (
            np.zeros((n, 4))
            if self.eyes is None
            else _as_array("eyes", self.eyes, np.float64, (n, 4))
        )
        if n > 1 and (np.diff(time) < 0).any():
            bad = int(np.argmax(np.diff(time) < 0)) + 1
            raise FrameError(f"time goes backwards at frame {bad}", column="time")
        for name, value in (
            ("schema", schema),
            ("time", time),
            ("weights", weights),
            ("tracked", tracked),
            ("head_rotation", head),
            ("head_translation", trans),
            ("eyes", eyes),
            ("source", dict(self.source)),
        ):
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return self.time.shape[0]

    @property
    def channels(self) -> tuple[str, ...]:
        """Channel names of ``weights`` columns."""
        return self.schema.channels

    def column(self, name: str) -> np.ndarray:
        """The (F,) float32 column of one channel."""
        return self.weights[:, self.schema.index[name]]

    def weights_in(self, schema: Schema | str) -> np.ndarray:
        """(F, K) float64 weights in another schema, through the channel tables
        (:func:`facecast.channels.conversion_matrix`), clamped to [0, 1]."""
        from facecast.channels import conversion_matrix

        w = self.weights.astype(np.float64) @ conversion_matrix(self.schema, schema)
        return np.clip(w, 0.0, 1.0, out=w)

    def select(self, index: slice | Sequence[int] | np.ndarray) -> FrameBatch:
        """Frames picked by a slice, an index array or a boolean mask (time stays ordered)."""
        return FrameBatch(
            time=self.time[index],
            weights=self.weights[index],
            schema=self.schema,
            tracked=self.tracked[index],
            head_rotation=self.head_rotation[index],
            head_translation=self.head_translation[index],
            eyes=self.eyes[index],
            source=self.source,
        )

    @staticmethod
    def concatenate(batches: Sequence[FrameBatch]) -> FrameBatch:
        """Join batches of one schema end to end."""
        if not batches:
            raise FrameError("nothing to concatenate")
        schema = batches[0].schema
        if any(b.schema.id != schema.id for b in batches):
            raise FrameError("cannot concatenate batches of different schemas", column="schema")
        return FrameBatch(
            time=np.concatenate([b.time for b in batches]),
            weights=np.concatenate([b.weights for b in batches]),
            schema=schema,
            tracked=np.concatenate([b.tracked for b in batches]),
            head_rotation=np.concatenate([b.head_rotation for b in batches]),
            head_translation=np.concatenate([b.head_translation for b in batches]),
            eyes=np.concatenate([b.eyes for b in batches]),
            source=batches[0].source,
        )
