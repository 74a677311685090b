"""One decoded tracker frame, as a decoder returns it, and batching of such frames."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from facecast.channels import get_schema
from facecast.frames import FrameBatch
from facecast.takes.journal import frame_dtype

__all__ = ["IDENTITY", "Frame", "frames_to_batch", "frames_to_records"]

IDENTITY = (1.0, 0.0, 0.0, 0.0)


@dataclass(slots=True)
class Frame:
    """A decoded frame.

    Attributes
    ----------
    schema : str
        Schema id of ``weights``.
    weights : (K,) float32
    source_time : float or None
        Seconds on the tracker's clock; None where the protocol sends none.
    tracked : bool
    head_rotation : (4,) float, w x y z
    head_translation : (3,) float
    eyes : (4,) float, degrees: left pitch, left yaw, right pitch, right yaw
    info : dict, optional
        Protocol details (device id, face id, frame number, ...).
    """

    schema: str
    weights: np.ndarray
    source_time: float | None = None
    tracked: bool = True
    head_rotation: Sequence[float] = IDENTITY
    head_translation: Sequence[float] = (0.0, 0.0, 0.0)
    eyes: Sequence[float] = (0.0, 0.0, 0.0, 0.0)
    info: dict[str, Any] | None = None


def frames_to_records(frames: Sequence[Frame], receive_times: Sequence[float]) -> np.ndarray:
    """Frames of one schema as a journal record array (source time defaults to receive time)."""
    k = len(get_schema(frames[0].schema)) if frames else 0
    rec = np.zeros(len(frames), dtype=frame_dtype(k))
    if not frames:
        return rec
    recv = np.asarray(receive_times, dtype=np.float64)
    rec["receive_time"] = recv
    src = np.array([np.nan if f.source_time is None else f.source_time for f in frames])
    rec["source_time"] = np.where(np.isnan(src), recv, src)
    rec["tracked"] = [f.tracked for f in frames]
    rec["weights"] = np.stack([f.weights for f in frames])
    rec["head_rotation"] = [f.head_rotation for f in frames]
    rec["head_translation"] = [f.head_translation for f in frames]
    rec["eyes"] = [f.eyes for f in frames]
    return rec


def frames_to_batch(
    frames: Sequence[Frame], receive_times: Sequence[float] | None = None
) -> FrameBatch:
    """Frames of one schema as a FrameBatch in arrival order (time = source time)."""
    recv = receive_times if receive_times is not None else [0.0] * len(frames)
    rec = frames_to_records(frames, recv)
    return FrameBatch(
        time=rec["source_time"],
        weights=rec["weights"],
        schema=frames[0].schema,
        tracked=rec["tracked"],
        head_rotation=rec["head_rotation"],
        head_translation=rec["head_translation"],
        eyes=rec["eyes"],
    )
