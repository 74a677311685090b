"""A synthetic six-emotion performance in ARKit weights, built from EMFACS prototypes.

The prototypes (``facecast.emotions``: ``data/emfacs.json``) list each emotion's action units and
the ARKit weights they stand for at the apex. The performance shows the emotions in the paper's
order (happiness, anger, disgust, surprise, fear, sadness), each with a smooth onset, an apex hold
and an offset, separated by neutral; eyes blink between emotions; the head sways slightly and the
gaze wanders (as eye angles and, as ARKit reports it too, eyeLook weights). Everything is
deterministic, with optional tracker noise from a seeded generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facecast.channels import gaze_weights, get_schema
from facecast.emotions import EMOTIONS, prototypes
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.quat import axis_angle, multiply

__all__ = ["EMOTIONS", "Pulse", "Segment", "calibration", "held_out", "prototypes", "six_emotions"]


@dataclass(frozen=True)
class Segment:
    """When one emotion is shown: onset start, apex start, apex end, offset end (seconds)."""

    emotion: str
    start: float
    apex_start: float
    apex_end: float
    end: float


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _timeline(names, fps, onset, apex, offset, gap):
    """Segments one after another, ``gap`` of rest before each and after the last: the frame
    times, each segment's (name, start, apex start, apex end, end) and its envelope (0 → 1 →
    0: a smoothstep onset, the hold, a smoothstep offset) at those times."""
    spans, t = [], gap
    for name in names:
        spans.append((name, t, t + onset, t + onset + apex, t + onset + apex + offset))
        t += onset + apex + offset + gap
    time = np.arange(round(t * fps) + 1) / fps
    envelopes = [
        _smoothstep((time - start) / onset) * (1.0 - _smoothstep((time - apex_end) / offset))
        for _, start, _, apex_end, _ in spans
    ]
    return time, spans, envelopes


def six_emotions(
    fps: float = 60.0,
    *,
    onset: float = 0.4,
    apex: float = 1.0,
    offset: float = 0.4,
    gap: float = 0.4,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    order: tuple[str, ...] = EMOTIONS,
    intensity: float = 1.0,
    gaze: tuple[float, float] = (3.0, 6.0),
) -> tuple[FrameBatch, list[Segment]]:
    """The six-emotion performance as ``arkit52`` frames.

    Parameters
    ----------
    fps : float
        Frame rate of the synthetic tracker (ARKit runs at 60).
    onset, apex, offset, gap : float
        Seconds of each emotion's rise, hold and fall, and of neutral between emotions.
    noise : float
        Standard deviation of Gaussian tracker noise added to the weights (clipped to [0, 1]).
    rng : numpy.random.Generator, optional
        Source of the noise; required when ``noise > 0``.
    order : tuple of str
        The emotions in the order shown (default: the paper's).
    intensity : float
        Scale of every prototype at the apex.
    gaze : (float, float)
        Amplitude in degrees of the wandering gaze's pitch and yaw.

    Returns
    -------
    frames : FrameBatch
        (F, 52) weights, head rotation, eye angles; all frames tracked.
    segments : list of Segment
        The timing of each emotion.
    """
    schema = get_schema("arkit52")
    unknown = set(order) - set(EMOTIONS)
    if unknown:
        raise FacecastError(f"unknown emotions {sorted(unknown)} (one of {', '.join(EMOTIONS)})")
    time, spans, envelopes = _timeline(order, fps, onset, apex, offset, gap)
    segments = [Segment(*span) for span in spans]
    n = len(time)
    weights = np.zeros((n, len(schema)))
    for seg, env in zip(segments, envelopes, strict=True):
        for name, w in prototypes()[seg.emotion].items():
            weights[:, schema.index[name]] += intensity * w * env
    # A blink (0.2 s) in the middle of every neutral gap.
    for start in [s.end + gap / 2 - 0.1 for s in segments[:-1]]:
        blink = np.sin(np.pi * np.clip((time - start) / 0.2, 0.0, 1.0))
        for name in ("eyeBlinkLeft", "eyeBlinkRight"):
            weights[:, schema.index[name]] = np.maximum(weights[:, schema.index[name]], blink)
    # the gaze wanders; ARKit reports it twice, as eye angles and as eyeLook weights
    gaze_yaw = gaze[1] * np.sin(2 * np.pi * time / 4.1)
    gaze_pitch = gaze[0] * np.sin(2 * np.pi * time / 2.7)
    eyes = np.stack([gaze_pitch, gaze_yaw, gaze_pitch, gaze_yaw], axis=1)
    for name, w in gaze_weights(eyes).items():
        weights[:, schema.index[name]] = w
    if noise > 0:
        if rng is None:
            raise FacecastError("noise needs an rng (numpy.random.Generator)")
        weights += rng.normal(0.0, noise, weights.shape)
    np.clip(weights, 0.0, 1.0, out=weights)
    yaw = np.radians(4.0) * np.sin(2 * np.pi * time / 5.0)
    pitch = np.radians(2.0) * np.sin(2 * np.pi * time / 3.3)
    head = multiply(axis_angle("y", yaw), axis_angle("x", pitch))
    batch = FrameBatch(
        time=time,
        weights=weights,
        schema=schema,
        head_rotation=head,
        eyes=eyes,
        source={"format": "facecast-demo", "generator": "six_emotions", "fps": fps},
    )
    return batch, segments


def held_out(fps: float = 60.0) -> tuple[FrameBatch, list[Segment]]:
    """A second performance that nothing in facecast was tuned on: the emotions in another
    order, at 80 % intensity, held longer and with slower onsets, with tracker noise (σ 0.02,
    seeded) and a gaze that wanders three times as far (±9° pitch, ±18° yaw)."""
    return six_emotions(
        fps,
        onset=0.6,
        apex=1.4,
        offset=0.5,
        gap=0.6,
        noise=0.02,
        rng=np.random.default_rng(2015),
        order=("fear", "happiness", "sadness", "surprise", "disgust", "anger"),
        intensity=0.8,
        gaze=(9.0, 18.0),
    )


@dataclass(frozen=True)
class Pulse:
    """When one channel of a calibration take moves alone: rise start, hold start, hold end,
    fall end (seconds)."""

    channel: str
    start: float
    apex_start: float
    apex_end: float
    end: float


def calibration(
    fps: float = 10.0,
    *,
    channels: tuple[str, ...] | None = None,
    onset: float = 0.3,
    apex: float = 0.5,
    offset: float = 0.3,
    gap: float = 0.4,
    peak: float = 1.0,
) -> tuple[FrameBatch, list[Pulse]]:
    """A calibration take: each ARKit channel in turn rises from 0 to ``peak``, holds and falls
    back while every other channel rests (head still, eyes ahead), so a re-tracked render of it
    says which channels a tracker can see on the character at all, and how far.

    ``channels`` default: the 43 ARKit channels but the eight eyeLook ones (the gaze is the eye
    angles' and is judged on its own) and ``tongueOut`` (no tracker here reads it).

    Raises
    ------
    FacecastError
        A channel that is not an ARKit channel, or none at all.
    """
    schema = get_schema("arkit52")
    if channels is None:
        from facecast.channels import GAZE_CHANNELS

        channels = tuple(c for c in schema.channels if c not in GAZE_CHANNELS and c != "tongueOut")
    unknown = [c for c in channels if c not in schema.index]
    if unknown or not channels:
        raise FacecastError(f"not ARKit channels: {', '.join(unknown) or '(none given)'}")
    if not 0.0 < peak <= 1.0:
        raise FacecastError(f"peak {peak:g} is outside (0, 1]")
    time, spans, envelopes = _timeline(channels, fps, onset, apex, offset, gap)
    pulses = [Pulse(*span) for span in spans]
    weights = np.zeros((len(time), len(schema)))
    for p, env in zip(pulses, envelopes, strict=True):
        k = schema.index[p.channel]
        weights[:, k] = np.maximum(weights[:, k], peak * env)
    batch = FrameBatch(
        time=time,
        weights=weights,
        schema=schema,
        source={"format": "facecast-demo", "generator": "calibration", "fps": fps},
    )
    return batch, pulses
