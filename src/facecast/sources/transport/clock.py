"""Time sanity for a live stream: the source clock where it is believable, arrival time elsewhere.

A packet's time is a claim. A frame rate of 0/0, a timestamp of 1e308 ms, a frame number of
2³¹−1, a sender whose timecodes repeat (pylivelinkface: 88 of 120 frames on one timestamp) or go
backwards would otherwise decide how long a take is. :class:`StreamClock` gives every frame a time
on one clock, in order:

- the first frame with a finite source time of at most :data:`MAX_SOURCE_TIME` seconds anchors
  the source clock (continuing from the frames before it, if they had none);
- a later frame keeps its source time (shifted by the clock's offset) when it moves forward from
  the last frame that kept its own, by no more than the arrival gap plus :data:`MAX_STEP`
  seconds (so a tracker sent faster than real time still keeps its own timing); it is never
  placed before the frame ahead of it;
- otherwise the frame gets the previous frame's time plus its arrival gap (at least
  :data:`MIN_STEP`), and ``fallbacks`` counts it;
- when :data:`REANCHOR` frames in a row were refused but their source times agree with each other
  (a sender restarted its clock), the clock re-anchors on them, and ``reanchors`` counts it.

So a take's length is bounded by what arrived (its arrival span plus :data:`MAX_STEP` per frame),
never by what a packet claims; times are strictly increasing.
"""

from __future__ import annotations

import itertools
import math

__all__ = ["MAX_SOURCE_TIME", "MAX_STEP", "MIN_STEP", "REANCHOR", "StreamClock"]

MAX_SOURCE_TIME = 1e10  # seconds: time.time() (OpenSeeFace) is ~1.8e9
MAX_STEP = 1.0
MIN_STEP = 1e-6
REANCHOR = 3


def _agree(refused: list[float]) -> bool:
    """Whether the refused source times form a clock of their own (enough, each step forward)."""
    steps = [b - a for a, b in itertools.pairwise(refused)]
    return len(refused) >= REANCHOR and all(0.0 < d <= MAX_STEP for d in steps)


class StreamClock:
    """Assign each arriving frame a believable, strictly increasing time (seconds)."""

    def __init__(self) -> None:
        self.fallbacks = 0
        self.reanchors = 0
        self._offset = 0.0
        self._last: tuple[float, float] | None = None  # (assigned time, arrival) of any frame
        self._anchor: tuple[float, float] | None = None  # the same, of the last that kept its own
        self._refused: list[float] = []  # raw source times refused in a row

    def _next(self, arrival: float) -> float:
        """Arrival-based time: the previous frame's time plus the arrival gap."""
        if self._last is None:
            return arrival
        last_t, last_r = self._last
        return last_t + max(arrival - last_r, MIN_STEP)

    def _keeps(self, source: float, arrival: float) -> bool:
        anchor_t, anchor_r = self._anchor
        step = source + self._offset - anchor_t
        return 0.0 < step <= max(arrival - anchor_r, 0.0) + MAX_STEP

    def assign(self, source: float | None, arrival: float) -> float:
        """The time of a frame whose packet claims ``source`` (None: no claim), arrived at
        ``arrival`` (local clock, seconds)."""
        sane = source is not None and math.isfinite(source) and abs(source) <= MAX_SOURCE_TIME
        if sane and self._anchor is None:  # the first claim to believe: continue from here
            t = source if self._last is None else self._next(arrival)
            self._offset = t - source
            kept = t
        elif sane and self._keeps(source, arrival):
            kept = source + self._offset  # the source clock itself, before any clamping
            # a fallback frame placed ahead of it (after a stall) stays ahead: order is kept
            t = kept if self._last is None else max(kept, self._last[0] + MIN_STEP)
        else:
            t = self._next(arrival)
            self.fallbacks += 1
            self._refused = [*self._refused[-(REANCHOR - 1) :], source] if sane else []
            if _agree(self._refused):  # a restarted sender clock: follow it from here
                self._offset = t - source
                self.reanchors += 1
                self._anchor, self._refused = (t, arrival), []
            self._last = (t, arrival)
            return t
        self._refused = []
        self._anchor, self._last = (kept, arrival), (t, arrival)
        return t
