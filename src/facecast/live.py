"""A live capture session for a front end: receive, preview, calibrate, record — no ``bpy``.

A :class:`LiveSession` owns one background :class:`~facecast.sources.transport.Receiver`. The
front end calls :meth:`LiveSession.poll` from its UI timer (Blender: ``bpy.app.timers``); each call
drains every received frame without blocking, appends all of them to the journal while recording
(so a take keeps every frame, and a crash loses at most the journal's flush interval), and returns
the rig values of the *newest* frame for the preview. Neutral calibration stores the current
weights and subtracts them (clipped at 0) from every later frame before retargeting; recorded
frames stay raw, and the neutral is saved in the take's metadata. Frames of another schema than
the take's are counted in ``other_schema``; a receiver that failed is reported in every pose's
``stats["failed"]`` (the front end shows it), and :meth:`LiveSession.stop` always stops it.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.retarget.engine import Retargeter
from facecast.sources.frame import Frame, frames_to_batch, frames_to_records
from facecast.sources.record import journal_path
from facecast.sources.transport import Receiver
from facecast.takes import JournalWriter, Take, read_journal

__all__ = ["LivePose", "LiveSession"]


@dataclass(frozen=True)
class LivePose:
    """What :meth:`LiveSession.poll` returns: the newest frame's rig values (or None when no
    frame arrived since the last poll), the frames drained, and the receiver's statistics."""

    values: np.ndarray | None
    channels: tuple[str, ...]
    received: int
    tracked: bool
    latency_ms: float | None
    stats: dict


class LiveSession:
    """Receive ``source`` on ``host:port`` and retarget with ``mapping`` onto ``rig``.

    Examples
    --------
    >>> s = LiveSession("livelinkface", port=11111).start()
    >>> pose = s.poll()                  # from a UI timer
    >>> s.start_recording("take.fctake"); ...; take = s.stop_recording()
    >>> s.stop()
    """

    def __init__(
        self,
        source: str = "livelinkface",
        port: int | None = None,
        host: str = "127.0.0.1",
        mapping: str | os.PathLike = "auto",
        rig: str | os.PathLike | None = None,
        allow: list[str] | None = None,
        follow: str | None = None,
    ) -> None:
        self.receiver = Receiver(source, port=port, host=host, allow=allow, follow=follow)
        self.retargeter = Retargeter(mapping, rig)
        self.neutral: np.ndarray | None = None
        self.neutral_schema: str | None = None
        self._last: tuple[float, Frame] | None = None
        self._journal: JournalWriter | None = None
        self._journal_schema: str | None = None
        self._take_path: Path | None = None
        self.recorded = 0
        self.other_schema = 0

    # -- life cycle

    def start(self) -> LiveSession:
        self.receiver.start()
        return self

    def stop(self) -> None:
        """Stop receiving; a recording in progress is finished (and saved) first."""
        try:
            if self.recording:
                try:
                    self.stop_recording()
                except FacecastError:  # nothing arrived: there is no take to save
                    pass
        finally:
            self.receiver.stop()

    @property
    def recording(self) -> bool:
        return self._take_path is not None

    @property
    def channels(self) -> tuple[str, ...]:
        return self.retargeter.channels

    # -- calibration

    def capture_neutral(self) -> None:
        """Take the newest frame's weights as the performer's neutral face."""
        self.poll()
        if self._last is None:
            raise FacecastError("no frame has arrived yet: nothing to calibrate on")
        frame = self._last[1]
        self.neutral = np.asarray(frame.weights, np.float32).copy()
        self.neutral_schema = frame.schema

    def clear_neutral(self) -> None:
        self.neutral = self.neutral_schema = None

    def _calibrated(self, batch: FrameBatch) -> FrameBatch:
        if self.neutral is None or batch.schema.id != self.neutral_schema:
            return batch
        w = np.clip(batch.weights - self.neutral, 0.0, None).astype(np.float32)
        return FrameBatch(
            time=batch.time, weights=w, schema=batch.schema, tracked=batch.tracked,
            head_rotation=batch.head_rotation, head_translation=batch.head_translation,
            eyes=batch.eyes,
        )  # fmt: skip

    def retarget(self, frame: Frame) -> np.ndarray:
        """(C,) rig values of one frame, calibrated."""
        batch = self._calibrated(frames_to_batch([frame]))
        return self.retargeter.process(batch).values[-1]

    # -- polling

    def poll(self) -> LivePose:
        """Drain the receiver (never blocks); journal every frame while recording; retarget the
        newest."""
        items = self.receiver.drain()
        if items and self._take_path is not None:
            self._append(items)
        elif self._journal is not None:
            self._journal.append(frames_to_records([], []))  # lets the journal flush on time
        values = None
        latency = None
        if items:
            self._last = items[-1]
            values = self.retarget(items[-1][1])
            latency = (time.time() - items[-1][0]) * 1000.0
        tracked = bool(self._last[1].tracked) if self._last else False
        stats = {**self.receiver.stats.as_dict(), "other_schema": self.other_schema}
        return LivePose(values, self.channels, len(items), tracked, latency, stats)

    # -- recording

    def start_recording(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        """Record every frame from now on into ``path`` (a ``.fctake``, via its journal)."""
        if self._take_path is not None:
            raise FacecastError("already recording", file=str(self._take_path))
        out = Path(path)
        if not out.parent.is_dir():
            raise FacecastError("the output folder does not exist", file=str(out))
        if journal_path(out).exists():
            raise FacecastError(
                "a journal of an earlier recording is in the way", file=str(journal_path(out))
            )
        self._take_path = out
        self._meta = {
            "source": self.receiver.spec.name,
            "port": self.receiver.port,
            "host": self.receiver.host,
            **(meta or {}),
        }
        self.recorded = self.other_schema = 0
        self.receiver.drain()  # the take starts now

    def _append(self, items: list[tuple[float, Frame]]) -> None:
        if self._journal is None:
            self._journal_schema = items[0][1].schema
            meta = {**self._meta, "source": {"protocol": self._meta["source"]}}
            if self.neutral is not None:
                meta["neutral"] = {"schema": self.neutral_schema, "weights": self.neutral.tolist()}
            self._journal = JournalWriter(
                journal_path(self._take_path), self._journal_schema, meta, 0.5
            )
        keep = [(t, f) for t, f in items if f.schema == self._journal_schema]
        self.other_schema += len(items) - len(keep)
        if keep:
            self._journal.append(frames_to_records([f for _, f in keep], [t for t, _ in keep]))
            self.recorded += len(keep)

    def stop_recording(self) -> Take:
        """Finish the take: every frame received since :meth:`start_recording`, saved."""
        if self._take_path is None:
            raise FacecastError("not recording")
        self.poll()
        out, journal = self._take_path, self._journal
        self._take_path = self._journal = None
        if journal is None:
            raise FacecastError(
                f"no frames received from {self.receiver.spec.name} on "
                f"{self.receiver.host}:{self.receiver.port}",
                file=str(out),
            )
        journal.close()
        jpath = journal_path(out)
        take = read_journal(jpath)
        meta = {
            k: v
            for k, v in take.meta.items()
            if not k.startswith("journal_") and k != "recovered_from_journal"
        }
        meta["stats"] = self.receiver.stats.as_dict()
        meta["other_schema_frames"] = self.other_schema
        final = Take(take.frames, take.source_time, take.receive_time, meta)
        final.save(out)
        jpath.unlink()
        return final
