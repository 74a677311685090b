"""Recording: every frame a receiver gets goes to a journal, and the journal becomes a take.

Nothing is dropped or overwritten (the paper's add-on polled one datagram per 40 ms timer tick).
The journal (``TAKE.journal`` beside the take) is flushed to disk twice a second, so killing the
process loses at most the last half second; ``load_take`` opens the journal of an interrupted
recording.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from facecast.checks import positive
from facecast.errors import FacecastError
from facecast.sources.frame import frames_to_records
from facecast.sources.transport import Receiver, Stats
from facecast.takes import JournalWriter, Take, read_journal

__all__ = ["RecordResult", "check_limits", "journal_path", "record", "record_video"]


@dataclass(frozen=True)
class RecordResult:
    """What a recording produced."""

    take: Take
    path: Path
    frames: int
    other_schema: int
    stats: dict


def journal_path(take_path: str | os.PathLike) -> Path:
    """Where the journal of a take being recorded lives."""
    p = Path(take_path)
    return p.with_name(p.name + ".journal")


def record(
    receiver: Receiver,
    output: str | os.PathLike,
    *,
    duration: float | None = None,
    frames: int | None = None,
    stop: threading.Event | None = None,
    on_tick: Callable[[int, Stats], None] | None = None,
    meta: dict | None = None,
    poll: float = 0.02,
    flush_interval: float = 0.5,
) -> RecordResult:
    """Record from a started receiver until ``duration`` seconds, ``frames`` frames, ``stop`` is
    set or Ctrl-C (with none of them: until stopped); what arrived is written as the take.

    Raises
    ------
    FacecastError
        Bad limits; no frame arrived; the receiver failed (after the take of what arrived is
        written); the journal or take cannot be written (the journal's path is named).
    """
    check_limits(duration, frames)
    out = Path(output)
    jpath = _check_output(out)
    journal: JournalWriter | None = None
    schema = None
    count = other = 0
    start = time.monotonic()
    info = {
        "source": receiver.spec.name,
        "port": receiver.port,
        "host": receiver.host,
        **(meta or {}),
    }
    try:
        while not receiver.failed:
            items = receiver.drain()
            if items:
                if journal is None:
                    schema = items[0][1].schema
                    journal = JournalWriter(
                        jpath,
                        schema,
                        {**info, "source": {"protocol": info["source"]}},
                        flush_interval,
                    )
                keep = [(t, f) for t, f in items if f.schema == schema]
                other += len(items) - len(keep)
                if frames is not None:
                    keep = keep[: max(0, frames - count)]
                if keep:
                    journal.append(frames_to_records([f for _, f in keep], [t for t, _ in keep]))
                    count += len(keep)
            elif journal is not None:
                journal.append(frames_to_records([], []))  # lets the journal flush on time
            if on_tick is not None:
                on_tick(count, receiver.stats)
            if frames is not None and count >= frames:
                break
            if duration is not None and time.monotonic() - start >= duration:
                break
            if stop is not None and stop.is_set():
                break
            time.sleep(poll)
    except KeyboardInterrupt:
        pass  # Ctrl-C ends a recording: what arrived becomes the take
    finally:
        if journal is not None:
            journal.close()
    failed = receiver.failed
    if journal is None:
        reason = failed or receiver.stats.last_error
        raise FacecastError(
            f"no frames received from {receiver.spec.name} on {receiver.host}:{receiver.port}"
            + (f" (receiver failed: {failed})" if failed else "")
            + (f" (last error: {reason})" if reason and not failed else "")
        )
    try:
        result = _finish(jpath, out, count, other, receiver.stats.as_dict())
    except FacecastError as e:
        raise FacecastError(f"{e}; the journal keeps what arrived", file=str(jpath)) from e
    if failed:
        raise FacecastError(
            f"the receiver failed: {failed}; the {count} frames before it were written",
            file=str(out),
        )
    return result


def check_limits(duration: float | None, frames: int | None) -> None:
    """Reject a duration that is not a positive finite number of seconds, or frames ≤ 0."""
    if duration is not None:
        positive(duration, "--duration")
    if frames is not None:
        positive(frames, "--frames")


def _check_output(out: Path) -> Path:
    """The journal path for ``out``; the folder must exist and no old journal be in the way."""
    if not out.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(out))
    jpath = journal_path(out)
    if jpath.exists():
        raise FacecastError(
            "a journal of an earlier recording is in the way (open it with facecast export, "
            "then remove it)",
            file=str(jpath),
        )
    return jpath


def _finish(jpath: Path, out: Path, count: int, other: int, stats: dict) -> RecordResult:
    """The closed journal becomes the take (atomically written); the journal is removed."""
    take = read_journal(jpath)
    meta_out = {
        k: v
        for k, v in take.meta.items()
        if not k.startswith("journal_") and k != "recovered_from_journal"
    }
    meta_out.update(stats=stats, other_schema_frames=other)
    final = Take(take.frames, take.source_time, take.receive_time, meta_out)
    final.save(out)
    jpath.unlink()
    return RecordResult(final, out, count, other, stats)


def record_video(
    video: str | int,
    output: str | os.PathLike,
    *,
    model: str | os.PathLike | None = None,
    frames: int | None = None,
    duration: float | None = None,
    meta: dict | None = None,
    flush_interval: float = 0.5,
) -> RecordResult:
    """Track a video file or camera with MediaPipe and record every frame (with its time) into a
    take, journaled like a network recording: a crash loses at most ``flush_interval`` seconds.

    Raises
    ------
    FacecastError
        Missing model, unreadable video, no decodable frame, or the take cannot be written.
    """
    from facecast.sources.mediapipe import video_frames

    out = Path(output)
    jpath = _check_output(out)
    shown = f"camera {video}" if isinstance(video, int) else str(video)
    info = {"source": "mediapipe", "video": shown, **(meta or {})}
    journal: JournalWriter | None = None
    count = tracked = 0
    try:
        for f in video_frames(video, model, frames, duration):
            if journal is None:
                journal = JournalWriter(
                    jpath, f.schema, {**info, "source": {"protocol": "mediapipe"}}, flush_interval
                )
            journal.append(frames_to_records([f], [time.time()]))
            count += 1
            tracked += bool(f.tracked)
    finally:
        if journal is not None:
            journal.close()
    if journal is None:
        raise FacecastError("no frames could be decoded from the video", file=shown)
    stats = {"frames": count, "tracked": tracked, "decode_errors": 0, "drops": 0}
    return _finish(jpath, out, count, 0, stats)
