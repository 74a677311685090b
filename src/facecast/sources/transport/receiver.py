"""Receivers: UDP, TCP client (with reconnect) and TCP server, each on a background thread.

A receiver binds ``127.0.0.1`` unless told otherwise; with ``allow`` only those sender addresses
are accepted (others are counted in ``stats.rejected``). Decoded frames go into a bounded ring
buffer with their receive time; when it is full the oldest frame is dropped and counted. A bad
packet is counted in ``stats.decode_errors`` (the last reason in ``stats.last_error``) and the
stream goes on.
"""

from __future__ import annotations

import math
import socket
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field

from facecast.errors import DecodeError, FacecastError, StreamOutOfStep
from facecast.sources.frame import Frame
from facecast.sources.registry import SOURCES, SourceSpec

__all__ = ["Receiver", "Stats"]

RECV_BUFFER = 4 * 1024 * 1024


@dataclass
class Stats:
    """Live counters of a receiver (read them from any thread; they only grow)."""

    packets: int = 0
    bytes: int = 0
    frames: int = 0
    decode_errors: int = 0
    rejected: int = 0
    drops: int = 0
    connections: int = 0
    last_error: str = ""
    last_sender: str = ""
    _recent: deque = field(default_factory=lambda: deque(maxlen=2048), repr=False)

    def note_frame(self, receive_time: float, source_time: float | None) -> None:
        self.frames += 1
        self._recent.append((receive_time, source_time))

    @property
    def rate(self) -> float:
        """Frames per second over the last second."""
        recent = list(self._recent)
        if not recent:
            return 0.0
        now = time.time()
        n = sum(1 for t, _ in recent if now - t <= 1.0)
        return float(n)

    @property
    def jitter_ms(self) -> float:
        """Standard deviation of (receive time − source time) over recent frames, milliseconds
        (NaN without source times); a constant clock offset does not count."""
        pairs = [(r, s) for r, s in list(self._recent) if s is not None]
        if len(pairs) < 3:
            return float("nan")
        d = [r - s for r, s in pairs]
        m = sum(d) / len(d)
        return 1000.0 * math.sqrt(sum((x - m) ** 2 for x in d) / (len(d) - 1))

    def as_dict(self) -> dict:
        """The counters, rate and jitter as plain data."""
        return {
            "packets": self.packets,
            "bytes": self.bytes,
            "frames": self.frames,
            "decode_errors": self.decode_errors,
            "rejected": self.rejected,
            "drops": self.drops,
            "connections": self.connections,
            "rate": self.rate,
            "jitter_ms": self.jitter_ms,
            "last_error": self.last_error,
        }


class Receiver:
    """Receive one source in the background.

    Parameters
    ----------
    source : str or SourceSpec
        A key of :data:`~facecast.sources.registry.SOURCES`.
    port : int, optional
        Port to listen on (UDP, TCP server) or to connect to (TCP client); 0 picks a free one.
    host : str
        Interface to bind (default loopback), or the tracker's host for a TCP client.
    allow : iterable of str, optional
        Sender addresses to accept; others are ignored and counted.
    capacity : int
        Frames the ring buffer holds before dropping the oldest.
    reconnect_delay : float
        Seconds between connection attempts of a TCP client.

    Examples
    --------
    >>> with Receiver("livelinkface", port=11111) as rx:
    ...     time.sleep(1)
    ...     frames = rx.drain()
    """

    def __init__(
        self,
        source: str | SourceSpec,
        port: int | None = None,
        host: str = "127.0.0.1",
        allow: Iterable[str] | None = None,
        capacity: int = 1 << 17,
        reconnect_delay: float = 1.0,
    ) -> None:
        if isinstance(source, str):
            if source not in SOURCES:
                raise FacecastError(f"unknown source {source!r} (sources: {', '.join(SOURCES)})")
            source = SOURCES[source]
        self.spec = source
        self.host = host
        self.requested_port = source.default_port if port is None else port
        self.allow = None if allow is None else {a.strip() for a in allow if a.strip()}
        self.stats = Stats()
        self.decoder = source.decoder()
        self.reconnect_delay = reconnect_delay
        self._buffer: deque[tuple[float, Frame]] = deque()
        self._capacity = capacity
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._sock: socket.socket | None = None
        self._stream_errors = 0
        self.port: int | None = None

    # -- life cycle

    def start(self) -> Receiver:
        """Open the socket (so ``port`` is known and errors surface here) and start the thread."""
        t = self.spec.transport
        try:
            if t == "udp":
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECV_BUFFER)
                s.bind((self.host, self.requested_port))
                s.settimeout(0.1)
                self._sock, self.port = s, s.getsockname()[1]
                target = self._run_udp
            elif t == "tcp-server":
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind((self.host, self.requested_port))
                s.listen(1)
                s.settimeout(0.1)
                self._sock, self.port = s, s.getsockname()[1]
                target = self._run_tcp_server
            elif t == "tcp-client":
                self.port = self.requested_port
                target = self._run_tcp_client
            else:
                raise FacecastError(f"source {self.spec.name} has no network transport")
        except OSError as e:
            raise FacecastError(
                f"cannot listen on {self.host}:{self.requested_port}: {e.strerror or e}"
            ) from e
        self._thread = threading.Thread(
            target=target, name=f"facecast-{self.spec.name}", daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and close the socket (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> Receiver:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- consumer side

    def drain(self) -> list[tuple[float, Frame]]:
        """Take every buffered (receive time, frame), oldest first."""
        with self._lock:
            items = list(self._buffer)
            self._buffer.clear()
        return items

    def latest(self) -> tuple[float, Frame] | None:
        """The newest frame without removing anything (for a live preview)."""
        with self._lock:
            return self._buffer[-1] if self._buffer else None

    # -- receive side

    def _accepts(self, address: str) -> bool:
        if self.allow is not None and address not in self.allow:
            self.stats.rejected += 1
            return False
        return True

    def _push(self, frames: list[Frame], now: float) -> None:
        if not frames:
            return
        with self._lock:
            for f in frames:
                if len(self._buffer) >= self._capacity:
                    self._buffer.popleft()
                    self.stats.drops += 1
                self._buffer.append((now, f))
        for f in frames:
            self.stats.note_frame(now, f.source_time)

    def _decode(self, data: bytes, now: float) -> None:
        try:
            frames = self.decoder.frames(data)
        except StreamOutOfStep:
            raise
        except DecodeError as e:
            self.stats.decode_errors += 1
            self.stats.last_error = str(e)
            return
        errors = getattr(self.decoder, "errors", None)
        if errors is not None and errors != self._stream_errors:
            self.stats.decode_errors += errors - self._stream_errors
            self.stats.last_error = self.decoder.last_error
            self._stream_errors = errors
        self._push(frames, now)

    def _run_udp(self) -> None:
        sock = self._sock
        while not self._stop.is_set():
            try:
                data, (addr, _port) = sock.recvfrom(65535)
            except TimeoutError:
                continue
            except OSError:
                break
            now = time.time()
            if not self._accepts(addr):
                continue
            self.stats.packets += 1
            self.stats.bytes += len(data)
            self.stats.last_sender = addr
            self._decode(data, now)

    def _serve_connection(self, conn: socket.socket) -> None:
        conn.settimeout(0.1)
        if hasattr(self.decoder, "reset_stream"):
            self.decoder.reset_stream()
        self.stats.connections += 1
        while not self._stop.is_set():
            try:
                chunk = conn.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not chunk:
                return
            self.stats.packets += 1
            self.stats.bytes += len(chunk)
            try:
                self._decode(chunk, time.time())
            except StreamOutOfStep as e:  # the stream lost its framing: drop the connection
                self.stats.decode_errors += 1
                self.stats.last_error = str(e)
                return

    def _run_tcp_server(self) -> None:
        sock = self._sock
        while not self._stop.is_set():
            try:
                conn, (addr, _port) = sock.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            with conn:
                if not self._accepts(addr):
                    continue
                self.stats.last_sender = addr
                self._serve_connection(conn)

    def _run_tcp_client(self) -> None:
        while not self._stop.is_set():
            try:
                conn = socket.create_connection((self.host, self.port), timeout=1.0)
            except OSError as e:
                self.stats.last_error = (
                    f"cannot connect to {self.host}:{self.port}: {e.strerror or e}"
                )
                self._stop.wait(self.reconnect_delay)
                continue
            with conn:
                self.stats.last_sender = self.host
                try:
                    if self.spec.hello:
                        conn.sendall(self.spec.hello)
                except OSError:
                    continue
                self._serve_connection(conn)
            if not self._stop.is_set():
                self._stop.wait(self.reconnect_delay)
