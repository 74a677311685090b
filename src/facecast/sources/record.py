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

from facecast.errors import FacecastError
from facecast.sources.frame import frames_to_records
from facecast.sources.transport import Receiver, Stats
from facecast.takes import JournalWriter, Take, read_journal

__all__ = ["RecordResult", "journal_path", "record"]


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
    """Record from a started receiver until ``duration`` seconds, ``frames`` frames or ``stop``.

    Raises
    ------
    FacecastError
        No frame arrived, or the journal or take cannot be written.
    """
    out = Path(output)
    if not out.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(out))
    jpath = journal_path(out)
    if jpath.exists():
        raise FacecastError(
            "a journal of an earlier recording is in the way (open it with facecast export, "
            "then remove it)",
            file=str(jpath),
        )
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
        while True:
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
    finally:
        if journal is not None:
            journal.close()
    if journal is None:
        raise FacecastError(
            f"no frames received from {receiver.spec.name} on {receiver.host}:{receiver.port}"
            + (f" (last error: {receiver.stats.last_error})" if receiver.stats.last_error else "")
        )
    take = read_journal(jpath)
    stats = receiver.stats.as_dict()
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
