"""Time sanity for a live stream: the source clock where it is believable, arrival time elsewhere.

A packet's time is a claim. A frame rate of 0/0, a timestamp of 1e308 ms, a frame number of
2³¹−1, a sender whose timecodes repeat (pylivelinkface: 88 of 120 frames on one timestamp) or go
backwards would otherwise decide how long a take is. :class:`StreamClock` gives every frame a time
on one clock, in order:

- the first frame keeps its source time if it has a finite one of at most :data:`MAX_SOURCE_TIME`
  seconds, else its arrival time;
- a later frame keeps its source time (shifted by the clock's offset) when it moves forward, by no
  more than the arrival gap plus :data:`MAX_STEP` seconds (so a tracker sent faster than real time
  still keeps its own timing);
- otherwise the frame gets the previous frame's time plus its arrival gap (at least
  :data:`MIN_STEP`), and ``fallbacks`` counts it;
- when :data:`REANCHOR` frames in a row were refused but their source times agree with each other
  (a sender restarted its clock), the clock re-anchors: the source clock is followed again from the
  current time on, and ``reanchors`` counts it.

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


class StreamClock:
    """Assign each arriving frame a believable, strictly increasing time (seconds)."""

    def __init__(self) -> None:
        self.fallbacks = 0
        self.reanchors = 0
        self._offset = 0.0
        self._last: tuple[float, float] | None = None  # (assigned time, arrival time)
        self._refused: list[float] = []  # raw source times refused in a row

    def _believable(self, source: float | None, arrival: float) -> bool:
        if source is None or not math.isfinite(source) or abs(source) > MAX_SOURCE_TIME:
            return False
        if self._last is None:
            return True
        last_t, last_r = self._last
        step = source + self._offset - last_t
        return 0.0 < step <= max(arrival - last_r, 0.0) + MAX_STEP

    def _consistent_refusals(self) -> bool:
        r = self._refused
        return len(r) >= REANCHOR and all(0.0 < b - a <= MAX_STEP for a, b in itertools.pairwise(r))

    def assign(self, source: float | None, arrival: float) -> float:
        """The time of a frame whose packet claims ``source`` (None: no claim), arrived at
        ``arrival`` (local clock, seconds)."""
        if self._believable(source, arrival):
            self._refused.clear()
            t = source + self._offset
        else:
            if self._last is None:
                t = arrival
                self._offset = 0.0
            else:
                last_t, last_r = self._last
                t = last_t + max(arrival - last_r, MIN_STEP)
            if source is not None and math.isfinite(source) and abs(source) <= MAX_SOURCE_TIME:
                self._refused = [*self._refused[-(REANCHOR - 1) :], source]
                if self._consistent_refusals():
                    self._offset = t - source  # follow the source clock again from here
                    self.reanchors += 1
                    self._refused.clear()
            else:
                self._refused.clear()
            self.fallbacks += 1
        self._last = (t, arrival)
        return t
