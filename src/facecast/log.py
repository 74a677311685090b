"""facecast's logging: the standard library's, under the ``facecast`` logger (each module logs to
``logging.getLogger(__name__)``).

A library does not configure logging; the ``facecast`` command does, from ``FACECAST_LOG``
(``debug``, ``info``, ``warning``; unset: warnings only, on stderr). Events that happen per
packet (a rejected datagram, an ignored sender, a clock fallback) go through
:class:`RateLimited`, so a hostile or broken sender at thousands of packets a second cannot
flood the log: a few lines per second per kind, then one line saying how many were left out.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

__all__ = ["LEVELS", "RateLimited", "configure"]

#: the levels ``FACECAST_LOG`` takes
LEVELS = {"debug": logging.DEBUG, "info": logging.INFO, "warning": logging.WARNING,
          "error": logging.ERROR}  # fmt: skip

_HANDLER_NAME = "facecast-cli"


def configure(level: str | None) -> None:
    """Send the ``facecast`` logger's records at ``level`` and above to stderr (the CLI calls
    this once); an unknown level name falls back to warnings."""
    logger = logging.getLogger("facecast")
    logger.setLevel(LEVELS.get((level or "warning").lower(), logging.WARNING))
    if not any(h.get_name() == _HANDLER_NAME for h in logger.handlers):
        handler = logging.StreamHandler()
        handler.set_name(_HANDLER_NAME)
        handler.setFormatter(logging.Formatter("facecast: %(levelname)s: %(name)s: %(message)s"))
        logger.addHandler(handler)


class RateLimited:
    """At most ``burst`` records per ``interval`` seconds for each kind of event (``key``); the
    first record after a quiet spell says how many of that kind were left out.

    Thread-safe: receivers log from their connection threads.
    """

    def __init__(
        self,
        logger: logging.Logger,
        interval: float = 1.0,
        burst: int = 3,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.logger, self.interval, self.burst, self.clock = logger, interval, burst, clock
        self._windows: dict[str, list] = {}  # key → [window start, records in it, left out]
        self._lock = threading.Lock()

    def log(self, level: int, key: str, message: str, *args: object) -> bool:
        """Log ``message % args`` unless ``key`` is over its budget; True when it was logged."""
        if not self.logger.isEnabledFor(level):
            return False
        now = self.clock()
        with self._lock:
            w = self._windows.setdefault(key, [now, 0, 0])
            if now - w[0] >= self.interval:
                w[0], w[1] = now, 0
            if w[1] >= self.burst:
                w[2] += 1
                return False
            w[1] += 1
            left_out, w[2] = w[2], 0
        if left_out:
            message += f" ({left_out} more like this left out)"
        self.logger.log(level, message, *args)
        return True

    def left_out(self, key: str) -> int:
        """Records of ``key`` left out since the last one logged."""
        with self._lock:
            return self._windows.get(key, [0, 0, 0])[2]
