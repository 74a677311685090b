"""The judge: re-track a rendered take with a face tracker and compare what it sees with the take
that drove the render — an objective stand-in for the paper's human raters (paper §5).

:func:`retrack` tracks every frame of a video with MediaPipe's Face Landmarker
(:mod:`facecast.sources.mediapipe`) and :func:`compare` sets what it saw against the reference
take, both as ARKit weights (the reference converted through the channel tables):

- **faces detected**: the fraction of video frames in which the tracker found a face;
- **per channel**: for each ARKit channel that moves in the reference (peak-to-peak ≥
  ``move_threshold`` over the part the video covers), Pearson r and the mean absolute error
  between the tracker's reading and the reference, after the best lag within ±``max_lag`` video
  frames (the lag that maximises r); the mean r over those channels; and how far the tracker's
  reading of each moved (``read_range``, peak-to-peak): a moving channel whose reading moved by
  less than :data:`FLAT_READING` is *flat* (``flat``, and a note), its r a correlation with the
  tracker's noise rather than a reading of the face (on this character MediaPipe's
  ``cheekSquint*`` and ``noseSneer*`` never read above 0.0001; mediapipe#4450 reports its
  ``noseSneer`` near 0 on real faces);
- **over the channels the tracker can see**: given a calibration of the character (``eval
  calibrate`` on the shapes: :func:`read_calibration`), the mean r again without the moving
  channels that calibration found *unseen* when each moved alone (``mean_r_seen``; the left-out
  channels in ``unseen``): what the face shows of the take where this tracker can judge it at
  all, beside ``mean_r`` over every moving channel;
- **expression recognition**: for each labelled segment (the take's ``labels`` metadata, which
  the demo writes, or a labels CSV), what the tracker saw at the apex (the mean over the
  segment's frames whose reference expression is at ≥ 90 % of its peak), minus the tracker's
  reading of the same face at rest (the median over the frames where the reference is neutral),
  is compared by cosine over the 52 weights with each emotion's prototype; the nearest is the
  recognised emotion. Each segment also keeps, for the channels of its intended emotion's
  prototype, what the take showed at the apex and what the tracker read there (rest-corrected,
  as compared): which of the prototype's signals the tracker missed;
- **a virtual respondent**: per segment, the intensity of each emotion — the projection of the
  apex reading onto the prototype, in units of the prototype (clipped to [0, 1]) — becomes a
  rating on the paper's 0–5 scale; these ratings make the paper's contingency tables (one rating
  per emotion scale and video), normalised and compared with the ideal table by the generalised
  Jaccard index with the study's own code (:mod:`facecast.evaluation.tables`). It is a tracker's
  reading, not people's.

Video frame ``i`` is taken at take time ``start + i / fps`` (the render puts take frame ``k`` at
``k / fps``). A video that starts later in the take (``start``) or ends before it is accepted and
said so in ``notes``; one that runs past the take's end is not the take that drove it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from facecast.channels import GAZE_CHANNELS, GAZE_FULL_DEG, gaze_weights, get_schema
from facecast.errors import FacecastError
from facecast.evaluation.design import EKMAN
from facecast.evaluation.tables import ideal_tables, jaccard, normalise
from facecast.frames import FrameBatch
from facecast.textfiles import csv_rows

__all__ = [
    "FLAT_READING",
    "LEVELS",
    "Label",
    "RetrackReport",
    "Visibility",
    "calibration_file",
    "compare",
    "gaze_weights",
    "read_calibration",
    "read_labels",
    "retrack_take",
    "take_labels",
    "visibility",
]

#: The paper's rating scale (0 = not at all … 5 = very much).
LEVELS = 6
#: A reference eyeBlink at or above this closes the eye for the open-eyed gaze figure (the frames
#: within two video frames of it are left out too).
BLINK_CLOSED = 0.1
#: a calibration's verdicts on a channel (:func:`visibility`; :func:`read_calibration` reads them)
VERDICTS = ("seen", "faint", "unseen")
#: a moving channel whose tracker reading moved (peak-to-peak) by less than this is flat: a
#: fifth of ``compare``'s default ``move_threshold``
FLAT_READING = 0.02
_ARKIT = "arkit52"


@dataclass(frozen=True)
class Label:
    """One labelled segment of a take: ``emotion`` shown from ``start`` to ``end`` (seconds)."""

    start: float
    end: float
    emotion: str


@dataclass
class RetrackReport:
    """What the tracker saw in a rendered video, against the take that drove it."""

    frames: int
    detected: float
    fps: float
    start: float
    covered: tuple[float, float]
    reference_duration: float
    mean_r: float | None
    gaze_r: float | None
    channels: dict[str, dict]
    segments: list[dict]
    jaccard: float | None
    jaccard_by_emotion: dict[str, float]
    notes: list[str] = field(default_factory=list)
    video: str | None = None
    reference: str | None = None
    model: dict | None = None
    gaze_r_open: float | None = None
    #: the moving channels a calibration found unseen (left out of ``mean_r_seen``); None
    #: without a calibration
    unseen: list[str] | None = None
    mean_r_seen: float | None = None
    calibration: str | None = None
    #: the moving channels whose reading moved by less than :data:`FLAT_READING`
    flat: list[str] = field(default_factory=list)

    def leave_out(self, unseen, calibration: str | None = None) -> None:
        """Set ``mean_r_seen``, the mean r without the channels in ``unseen`` (those a
        calibration found unseen), and ``unseen`` to those of them that move in this take;
        ``calibration`` names the calibration's file."""
        blind = set(unseen)
        self.unseen = [c for c in self.channels if c in blind]
        rest = [c["r"] for name, c in self.channels.items() if name not in blind]
        self.mean_r_seen = round(float(np.mean(rest)), 4) if rest else None
        self.calibration = calibration

    @property
    def emotions(self) -> dict[str, str | None]:
        """Intended → recognised, per labelled segment (a repeated emotion gets ``#2``, …)."""
        out: dict[str, str | None] = {}
        for s in self.segments:
            key, n = s["emotion"], 1
            while key in out:
                n += 1
                key = f"{s['emotion']}#{n}"
            out[key] = s["recognised"]
        return out

    @property
    def recognised(self) -> int:
        """How many labelled segments the tracker's reading recognised as intended."""
        return sum(1 for s in self.segments if s["recognised"] == s["emotion"])

    def as_dict(self) -> dict:
        return {
            "video": self.video,
            "reference": self.reference,
            "frames": self.frames,
            "detected": self.detected,
            "fps": self.fps,
            "start": self.start,
            "covered": list(self.covered),
            "reference_duration": self.reference_duration,
            "mean_r": self.mean_r,
            "gaze_r": self.gaze_r,
            "gaze_r_open": self.gaze_r_open,
            "mean_r_seen": self.mean_r_seen,
            "unseen": self.unseen,
            "calibration": self.calibration,
            "flat": self.flat,
            "channels": self.channels,
            "emotions": self.emotions,
            "recognised": self.recognised,
            "labelled": len(self.segments),
            "segments": self.segments,
            "jaccard": self.jaccard,
            "jaccard_by_emotion": self.jaccard_by_emotion,
            "respondent": "virtual: a face tracker's reading (MediaPipe), not people's ratings",
            "model": self.model,
            "notes": self.notes,
        }


def _prototypes() -> np.ndarray:
    """(6, 52) ARKit prototypes in :data:`EKMAN` order."""
    from facecast.emotions import prototypes

    idx = get_schema(_ARKIT).index
    out = np.zeros((len(EKMAN), len(idx)))
    for e, name in enumerate(EKMAN):
        for ch, w in prototypes()[name].items():
            out[e, idx[ch]] = w
    return out


def read_labels(path: str | os.PathLike) -> list[Label]:
    """A labels CSV: header ``start,end,emotion``, one segment a row (seconds, one of the six).

    Raises
    ------
    FacecastError
        Naming the file, row and column of the first bad cell.
    """
    path = Path(path)
    try:
        text = path.read_text("utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise FacecastError(f"cannot read the labels: {e}", file=str(path)) from e
    lines = csv_rows(text, str(path), error=FacecastError)
    if not lines or [c.strip().lower() for c in lines[0][1][:3]] != ["start", "end", "emotion"]:
        raise FacecastError("the header must be start,end,emotion", file=str(path), row=1)
    out = []
    for n, row in lines[1:]:
        if len(row) < 3:
            raise FacecastError("needs start,end,emotion", file=str(path), row=n)
        vals = []
        for col, cell in zip(("start", "end"), row[:2], strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise FacecastError(f"{cell!r} is not a number", file=str(path), row=n,
                                    column=col) from None  # fmt: skip
            if not np.isfinite(v) or v < 0:
                raise FacecastError(f"{cell!r} is not a time in seconds", file=str(path), row=n,
                                    column=col)  # fmt: skip
            vals.append(v)
        emotion = row[2].strip().lower()
        if emotion not in EKMAN:
            raise FacecastError(f"{row[2]!r} is not one of {', '.join(EKMAN)}", file=str(path),
                                row=n, column="emotion")  # fmt: skip
        if vals[1] <= vals[0]:
            raise FacecastError("end must be after start", file=str(path), row=n, column="end")
        out.append(Label(vals[0], vals[1], emotion))
    if not out:
        raise FacecastError("no labelled segments", file=str(path))
    return out


def calibration_file(path: str | os.PathLike) -> Path:
    """An ``eval calibrate`` result's file: ``path``, or the ``calibration.json`` in it when it is
    the folder ``eval calibrate`` wrote."""
    path = Path(path)
    return path / "calibration.json" if path.is_dir() else path


def read_calibration(path: str | os.PathLike) -> list[str]:
    """The channels an ``eval calibrate`` run found unseen: its ``calibration.json``, or the
    folder holding it.

    Raises
    ------
    FacecastError
        Naming the file (and the field) when it is missing, not JSON or not a calibration.
    """
    path = calibration_file(path)
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise FacecastError(f"cannot read the calibration: {e}", file=str(path)) from None
    except json.JSONDecodeError as e:
        raise FacecastError(f"not JSON ({e.msg}, line {e.lineno})", file=str(path)) from None
    channels = data.get("channels") if isinstance(data, dict) else None
    if not isinstance(channels, dict) or not channels:
        raise FacecastError("not an eval calibrate result: no channels", file=str(path),
                            column="channels")  # fmt: skip
    known = set(get_schema(_ARKIT).channels)
    out = []
    for name, c in channels.items():
        verdict = c.get("verdict") if isinstance(c, dict) else None
        if name not in known:
            raise FacecastError(f"{name!r} is not an ARKit channel", file=str(path),
                                column="channels")  # fmt: skip
        if verdict not in VERDICTS:
            raise FacecastError(f"{name}: verdict {verdict!r} is not seen, faint or unseen",
                                file=str(path), column="verdict")  # fmt: skip
        if verdict == "unseen":
            out.append(name)
    return out


def take_labels(meta: dict) -> list[Label]:
    """The labelled segments a take carries in its metadata (``labels``: [start, end, emotion])."""
    out = []
    for item in meta.get("labels") or []:
        try:
            start, end, emotion = float(item[0]), float(item[1]), str(item[2])
        except (TypeError, ValueError, IndexError):
            continue
        if emotion in EKMAN and end > start:
            out.append(Label(start, end, emotion))
    return out


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    den = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / den) if den > 1e-12 else 0.0


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    den = np.linalg.norm(a) * np.linalg.norm(b)
    return float(a @ b / den) if den > 1e-12 else 0.0


def compare(
    observed: FrameBatch,
    reference: FrameBatch,
    *,
    fps: float | None = None,
    start: float = 0.0,
    labels: list[Label] | None = None,
    max_lag: int = 5,
    move_threshold: float = 0.1,
) -> RetrackReport:
    """Compare a tracker's reading of a video (``observed``, one frame per video frame) with the
    ``reference`` frames that drove it (see the module docstring).

    Raises
    ------
    FacecastError
        The video runs past the reference's end, or ``start`` is outside the reference.
    """
    n = len(observed)
    if fps is None:  # a video's frames are at i / fps
        fps = round(1.0 / float(np.median(np.diff(observed.time))), 6) if n > 1 else 30.0
    t_ref = reference.time
    duration = float(t_ref[-1] - t_ref[0]) if len(reference) else 0.0
    if not 0.0 <= start <= duration:
        raise FacecastError(f"--start {start:g} s is outside the take (0 to {duration:.3f} s)")
    t_video = start + np.arange(n) / fps
    end = float(t_video[-1]) if n else start
    if end > duration + 1.5 / fps:
        raise FacecastError(
            f"the video is {n} frames at {fps:g} fps ({end - start:.2f} s from {start:g} s) but "
            f"the take is {duration:.2f} s long: not the take that drove this video"
        )
    notes = []
    if start > 0:
        notes.append(f"the video starts {start:.2f} s into the take")
    if end < duration - 1.5 / fps:
        notes.append(f"the video ends at {end:.2f} s, before the take's end at {duration:.2f} s")
    names = get_schema(_ARKIT).channels
    obs = observed.weights_in(_ARKIT)
    ref_w = reference.weights_in(_ARKIT)
    look = [names.index(c) for c in GAZE_CHANNELS]
    if np.ptp(ref_w[:, look], axis=0).max() < move_threshold and np.ptp(reference.eyes) > 0.5:
        # the take's gaze is in its eye angles (FaceShift, the demo): as ARKit would weigh them
        ref_w = ref_w.copy()
        for c, w in gaze_weights(reference.eyes).items():
            ref_w[:, names.index(c)] = w
        notes.append(f"the take's gaze is its eye angles, read as eyeLook weights "
                     f"({GAZE_FULL_DEG:g}° = 1)")  # fmt: skip
    seen = observed.tracked.astype(bool)
    detected = float(seen.mean()) if n else 0.0
    if n and not seen.any():
        notes.append("the tracker found no face in any frame")

    def ref_at(times: np.ndarray) -> np.ndarray:
        rel = times + t_ref[0]
        return np.stack([np.interp(rel, t_ref, ref_w[:, k]) for k in range(len(names))], axis=1)

    lags = range(-max_lag, max_lag + 1)
    shifted = {lag: ref_at(t_video + lag / fps) for lag in lags}  # reference ahead by lag
    base = shifted[0]
    moving = np.flatnonzero(np.ptp(base, axis=0) >= move_threshold) if n else []
    channels: dict[str, dict] = {}
    if seen.sum() >= 3:
        for k in moving:
            best = None
            for lag in lags:
                r = _pearson(obs[seen, k], shifted[lag][seen, k])
                if best is None or r > best[0] + 1e-12:
                    mae = float(np.abs(obs[seen, k] - shifted[lag][seen, k]).mean())
                    best = (r, mae, lag)
            channels[names[k]] = {"r": round(best[0], 4), "mae": round(best[1], 4),
                                  "lag": best[2],
                                  "read_range": round(float(np.ptp(obs[seen, k])), 6)}  # fmt: skip
        # the gaze again on the frames where the reference's eyes are open: a blink hides the
        # iris, and the tracker reads the closing lids as a look down (eval calibrate)
        blink = base[:, [names.index("eyeBlinkLeft"), names.index("eyeBlinkRight")]].max(axis=1)
        shut = blink >= BLINK_CLOSED
        closed = shut.copy()
        for step in (1, 2):  # and two frames either side
            closed[step:] |= shut[:-step]
            closed[:-step] |= shut[step:]
        open_ = seen & ~closed
        gazes = [c for c in GAZE_CHANNELS if c in channels] if open_.sum() >= 3 else []
        for name in gazes:
            k = names.index(name)
            r = max(_pearson(obs[open_, k], shifted[lag][open_, k]) for lag in lags)
            channels[name]["r_open"] = round(r, 4)
    mean_r = float(np.mean([c["r"] for c in channels.values()])) if channels else None
    flat = [name for name, c in channels.items() if c["read_range"] < FLAT_READING]
    if flat:
        notes.append(
            f"the tracker's reading of {len(flat)} of the {len(channels)} moving channels moved "
            f"by less than {FLAT_READING:g} ({', '.join(flat)}): their r is over its noise, not a "
            f"reading of the face"
        )
    gaze = [c["r"] for name, c in channels.items() if name in GAZE_CHANNELS]
    gaze_open = [c["r_open"] for c in channels.values() if "r_open" in c]
    segments, jac, jac_by = _judge(obs, base, seen, t_video, labels or [], notes)
    return RetrackReport(
        frames=n,
        detected=round(detected, 4),
        fps=float(fps),
        start=float(start),
        covered=(float(start), round(end, 4)),
        reference_duration=round(duration, 4),
        mean_r=None if mean_r is None else round(mean_r, 4),
        gaze_r=round(float(np.mean(gaze)), 4) if gaze else None,
        gaze_r_open=round(float(np.mean(gaze_open)), 4) if gaze_open else None,
        channels=channels,
        segments=segments,
        jaccard=jac,
        jaccard_by_emotion=jac_by,
        notes=notes,
        flat=flat,
    )


def _judge(obs, ref, seen, t_video, labels, notes):
    """Recognition per labelled segment and the virtual respondent's Jaccard."""
    protos = _prototypes()
    names = get_schema(_ARKIT).channels
    expressive = protos.any(axis=0)  # the channels any prototype uses
    energy = ref[:, expressive].sum(axis=1)
    rest = seen & (ref[:, expressive].max(axis=1) < 0.05)
    baseline = np.median(obs[rest], axis=0) if rest.sum() >= 3 else np.zeros(obs.shape[1])
    if labels and rest.sum() < 3:
        notes.append("fewer than 3 neutral frames: the tracker's reading is not rest-corrected")
    counts = np.zeros((1, len(EKMAN), len(EKMAN), LEVELS))
    segments = []
    for lab in labels:
        inside = (t_video >= lab.start) & (t_video <= lab.end)
        seg = {"emotion": lab.emotion, "start": lab.start, "end": lab.end, "recognised": None}
        if not inside.any():
            seg["note"] = "outside the video"
            segments.append(seg)
            continue
        peak = energy[inside].max()
        apex = inside & (energy >= 0.9 * peak) & seen
        seg["apex_frames"] = int(apex.sum())
        if not apex.any():
            seg["note"] = "no face detected at the apex"
            segments.append(seg)
            continue
        d = obs[apex].mean(axis=0) - baseline
        cos = [_cosine(d, p) for p in protos]
        intensity = np.clip(protos @ d / (protos * protos).sum(axis=1), 0.0, 1.0)
        levels = np.rint(intensity * (LEVELS - 1)).astype(int)
        e = EKMAN.index(lab.emotion)
        counts[0, e, np.arange(len(EKMAN)), levels] += 1
        shown = ref[apex].mean(axis=0)
        seg.update(
            recognised=EKMAN[int(np.argmax(cos))],
            cosine={name: round(c, 4) for name, c in zip(EKMAN, cos, strict=True)},
            ratings={name: int(v) for name, v in zip(EKMAN, levels, strict=True)},
            apex={
                names[k]: {"shown": round(float(shown[k]), 4), "read": round(float(d[k]), 4)}
                for k in np.flatnonzero(protos[e])
            },
        )
        segments.append(seg)
    rated = counts[0].sum(axis=(1, 2)) > 0
    if not rated.any():
        return segments, None, {}
    table, totals = normalise(counts, 0)
    j = jaccard(table[0], ideal_tables(totals, LEVELS))
    by = {EKMAN[e]: round(float(j[e]), 4) for e in np.flatnonzero(rated)}
    return segments, round(float(np.mean(list(by.values()))), 4), by


def retrack_take(
    video: str | os.PathLike,
    take,
    *,
    reference_name: str = "",
    model: str | os.PathLike | None = None,
    labels: str | os.PathLike | list[Label] | None = None,
    start: float = 0.0,
    max_lag: int = 5,
    calibration: str | os.PathLike | None = None,
    progress: Callable[[int, int | None], None] | None = None,
) -> RetrackReport:
    """Track every frame of ``video`` and compare with the ``take`` that drove it (named
    ``reference_name`` in errors and the report; ``progress(done, total)`` after each tracked
    frame); with a ``calibration`` (:func:`read_calibration`), also the mean r over the
    channels it found the tracker can see. :func:`facecast.pipeline.retrack` takes the take's
    file.

    Raises
    ------
    FacecastError
        Missing or unreadable video, take, labels, calibration or model (naming the file); a
        take of another length than the video.
    """
    from facecast.sources.mediapipe import model_info, read_video

    if isinstance(labels, (str, os.PathLike)):
        labels = read_labels(labels)
    elif labels is None:
        labels = take_labels(take.meta)
    unseen = None if calibration is None else read_calibration(calibration)
    info = model_info(model)
    observed = read_video(str(video), model, progress=progress)
    try:
        report = compare(observed, take.frames, start=start, labels=labels, max_lag=max_lag)
    except FacecastError as e:
        raise FacecastError(e.message, file=reference_name or None) from None
    if not labels:
        report.notes.append("no labelled segments (give --labels CSV): no emotions judged")
    if unseen is not None:
        report.leave_out(unseen, os.fspath(calibration))
    report.video, report.reference, report.model = str(video), reference_name, info
    return report


#: A channel is *seen* when the tracker's reading follows it (r ≥ 0.5) and moves by at least a
#: tenth of the input; *faint* when it is not seen but r ≥ 0.3 (a weak trace, or one that hardly
#: moves); otherwise *unseen*.
SEEN_R, FAINT_R, SEEN_RESPONSE = 0.5, 0.3, 0.1


@dataclass
class Visibility:
    """Which channels a tracker can see on a character: a calibration take's render re-tracked
    (:func:`visibility`)."""

    frames: int
    detected: float
    channels: dict[str, dict]
    notes: list[str] = field(default_factory=list)
    video: str | None = None
    mapping: str | None = None

    def verdicts(self, verdict: str) -> list[str]:
        """The channels with that verdict (``seen``, ``faint``, ``unseen``), in take order."""
        return [name for name, c in self.channels.items() if c["verdict"] == verdict]

    def as_dict(self) -> dict:
        return {
            "video": self.video,
            "mapping": self.mapping,
            "frames": self.frames,
            "detected": self.detected,
            "channels": self.channels,
            **{v: self.verdicts(v) for v in VERDICTS},
            "notes": self.notes,
        }


def visibility(
    observed: FrameBatch,
    reference: FrameBatch,
    *,
    fps: float | None = None,
    max_lag: int = 5,
    move_threshold: float = 0.1,
) -> Visibility:
    """What a tracker sees of a calibration take (each channel moving alone:
    :func:`facecast.demo.performance.calibration`), per channel that moves in ``reference``:

    - ``r`` and ``lag``: as :func:`compare` (the tracker's reading of that channel against the
      input over the whole take, best lag within ±``max_lag`` frames), so a channel that also
      rises when others move scores lower;
    - ``response``: the tracker's reading of the channel at its apex (input ≥ 90 % of its peak)
      less its reading at rest (every input below 0.02), per unit of input;
    - ``also``: up to three other channels whose reading rose by ≥ 0.1 at that apex (cross-talk);
    - ``verdict``: seen, faint or unseen (:data:`SEEN_R`, :data:`FAINT_R`, :data:`SEEN_RESPONSE`).
    """
    report = compare(observed, reference, fps=fps, max_lag=max_lag, move_threshold=move_threshold)
    names = get_schema(_ARKIT).channels
    obs = observed.weights_in(_ARKIT).astype(np.float64)
    ref_w = reference.weights_in(_ARKIT).astype(np.float64)
    t_ref = reference.time
    t_video = t_ref[0] + np.arange(len(observed)) / report.fps
    ref = np.stack([np.interp(t_video, t_ref, ref_w[:, k]) for k in range(len(names))], axis=1)
    seen = observed.tracked.astype(bool)
    rest = seen & (ref.max(axis=1) < 0.02)
    notes = list(report.notes)
    if rest.sum() < 3:
        notes.append("fewer than 3 frames at rest: readings are not rest-corrected")
        baseline = np.zeros(len(names))
    else:
        baseline = np.median(obs[rest], axis=0)
    channels: dict[str, dict] = {}
    # in the take's order: by when each channel first reaches its peak
    order = sorted(report.channels, key=lambda n: int(np.argmax(ref[:, names.index(n)])))
    for name in order:
        c, k = report.channels[name], names.index(name)
        apex = seen & (ref[:, k] >= 0.9 * ref[:, k].max())
        if not apex.any():
            channels[name] = {**c, "response": None, "also": {}, "verdict": "unseen"}
            continue
        d = obs[apex].mean(axis=0) - baseline
        response = float(d[k] / ref[apex, k].mean())
        others = [j for j in np.argsort(-d) if j != k and d[j] >= 0.1][:3]
        verdict = (
            "seen" if c["r"] >= SEEN_R and response >= SEEN_RESPONSE
            else "faint" if c["r"] >= FAINT_R
            else "unseen"
        )  # fmt: skip
        channels[name] = {
            "r": c["r"],
            "lag": c["lag"],
            "response": round(response, 4),
            "also": {names[j]: round(float(d[j]), 4) for j in others},
            "verdict": verdict,
        }
    return Visibility(frames=report.frames, detected=report.detected, channels=channels,
                      notes=notes)  # fmt: skip
