"""Receivers: UDP, TCP client (with reconnect) and TCP server, each on a background thread.

A receiver binds ``127.0.0.1`` unless told otherwise (IPv6 addresses such as ``::1`` work too);
with ``allow`` only senders in those addresses, CIDR ranges or host names are accepted (others are
counted in ``stats.rejected``). Decoded frames go into a bounded ring buffer with their receive
time; when it is full the oldest frame is dropped and counted.

Nothing a peer sends can stop a receiver: a bad packet is counted in ``stats.decode_errors`` (the
last reason in ``stats.last_error``) and the stream goes on, whatever the decoder raised. Each
frame's time goes through a :class:`~facecast.sources.transport.clock.StreamClock`, so bogus
timestamps fall back to arrival time (``stats.time_fallbacks``). Several senders on one port are
told apart by the source's ``follow`` key (Live Link Face subject, OpenSeeFace face id, VMC sender
address, TCP connection): the first seen is followed unless ``follow`` names one, and frames of the
others are counted in ``stats.ignored``. Datagrams the kernel dropped because the socket buffer was
full are read from ``SO_RXQ_OVFL`` into ``stats.kernel_drops`` (Linux; None where not measured).

A failure that is not a packet's fault (the socket broke, a bug) ends the receiver loudly:
``stats.failed`` names it, and :func:`~facecast.sources.record.record` and the live session report
it.
"""

from __future__ import annotations

import ipaddress
import logging
import math
import socket
import struct
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field

from facecast.checks import port as check_port
from facecast.errors import DecodeError, FacecastError, StreamOutOfStep
from facecast.log import RateLimited
from facecast.sources.frame import Frame
from facecast.sources.registry import SOURCES, SourceSpec
from facecast.sources.transport.clock import StreamClock

__all__ = ["Receiver", "Stats", "parse_allow"]

RECV_BUFFER = 4 * 1024 * 1024
SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)  # Linux ≥ 2.6.33
MAX_CONNECTIONS = 4
IDLE_TIMEOUT = 10.0  # seconds without a byte before a TCP server closes a connection
_DECODER_COUNTERS = ("bad_messages", "unknown_count")
_U32 = struct.Struct("I")
_log = logging.getLogger(__name__)
_per_packet = RateLimited(_log)  # a few lines a second per kind, whatever a sender does


@dataclass
class Stats:
    """Live counters of a receiver (read them from any thread; they only grow)."""

    packets: int = 0
    bytes: int = 0
    frames: int = 0
    decode_errors: int = 0
    bad_messages: int = 0
    unknown_names: int = 0
    rejected: int = 0
    ignored: int = 0
    drops: int = 0
    kernel_drops: int | None = None
    time_fallbacks: int = 0
    connections: int = 0
    receive_buffer: int = 0
    following: str = ""
    last_error: str = ""
    last_sender: str = ""
    failed: str = ""
    _recent: deque = field(default_factory=lambda: deque(maxlen=2048), repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def count(self, **increments: int) -> None:
        """Add to counters (safe from several connection threads)."""
        with self._lock:
            for name, n in increments.items():
                setattr(self, name, getattr(self, name) + n)

    def error(self, reason: str) -> None:
        """Count one rejected packet and keep its reason."""
        with self._lock:
            self.decode_errors += 1
            self.last_error = reason[:300]
        _per_packet.log(logging.WARNING, "decode", "packet rejected: %s", reason[:300])

    def note_frame(self, receive_time: float, source_time: float | None) -> None:
        self.frames += 1
        self._recent.append((receive_time, source_time))

    @property
    def rate(self) -> float:
        """Frames per second over the last second."""
        now = time.time()
        return float(sum(1 for t, _ in list(self._recent) if now - t <= 1.0))

    @property
    def jitter_ms(self) -> float:
        """Standard deviation of (receive time − frame time) over recent frames, milliseconds
        (NaN with fewer than 3 frames); a constant clock offset does not count."""
        d = [r - s for r, s in list(self._recent) if s is not None and math.isfinite(r - s)]
        if len(d) < 3:
            return float("nan")
        m = math.fsum(d) / len(d)
        var = math.fsum((x - m) ** 2 for x in d) / (len(d) - 1)
        return 1000.0 * math.sqrt(var) if math.isfinite(var) else float("nan")

    def as_dict(self) -> dict:
        """The counters, rate and jitter as plain data."""
        out = {k: v for k, v in self.__dict__.items() if not k.startswith("_")}
        out.update(rate=self.rate, jitter_ms=self.jitter_ms)
        return out


def parse_allow(items: Iterable[str]) -> list[ipaddress.IPv4Network | ipaddress.IPv6Network]:
    """Sender addresses, CIDR ranges (``192.168.1.0/24``) or host names → networks to accept.

    Raises
    ------
    FacecastError
        An empty entry, or a name that does not resolve.
    """
    nets = []
    for raw in items:
        item = raw.strip()
        if not item:
            raise FacecastError("--allow has an empty entry (give addresses, ranges or host names)")
        try:
            nets.append(ipaddress.ip_network(item, strict=False))
            continue
        except ValueError:
            pass
        try:
            infos = socket.getaddrinfo(item, None)
        except (OSError, UnicodeError) as e:
            raise FacecastError(
                f"--allow {item!r} is not an address, a CIDR range or a known host name "
                f"({getattr(e, 'strerror', None) or e})"
            ) from None
        nets += [ipaddress.ip_network(info[4][0].split("%")[0]) for info in infos]
    return nets


def _address(text: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        a = ipaddress.ip_address(text.split("%")[0])
    except ValueError:
        return None
    return a.ipv4_mapped or a if isinstance(a, ipaddress.IPv6Address) else a


class _Feed:
    """One stream's decoder, and how many of its internal counters the stats already have."""

    def __init__(self, decoder: object) -> None:
        self.decoder = decoder
        self.seen: dict[str, int] = {}

    def new_counts(self) -> dict[str, int]:
        """Counter increases since the last call (``errors`` of a stream decoder included)."""
        out = {}
        for name in ("errors", *_DECODER_COUNTERS):
            now = getattr(self.decoder, name, None)
            if isinstance(now, int) and now != self.seen.get(name, 0):
                out[name] = now - self.seen.get(name, 0)
                self.seen[name] = now
        return out


class Receiver:
    """Receive one source in the background.

    Parameters
    ----------
    source : str or SourceSpec
        A key of :data:`~facecast.sources.registry.SOURCES`.
    port : int, optional
        Port to listen on (UDP, TCP server) or to connect to (TCP client); 0 picks a free one.
    host : str
        Interface to bind (default loopback; ``::1`` or ``::`` for IPv6), or the tracker's host
        for a TCP client.
    allow : iterable of str, optional
        Sender addresses, CIDR ranges or host names to accept; others are ignored and counted.
    capacity : int
        Frames the ring buffer holds before dropping the oldest.
    reconnect_delay : float
        Seconds between connection attempts of a TCP client.
    follow : str, optional
        The stream to keep when several senders share the port (a Live Link Face subject name,
        an OpenSeeFace face id, a VMC sender address); default: the first seen.
    receive_buffer : int
        Bytes asked for the UDP socket's kernel buffer (a burst waits there; the kernel may
        grant less, see ``stats.receive_buffer``).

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
        follow: str | None = None,
        receive_buffer: int = RECV_BUFFER,
    ) -> None:
        if isinstance(source, str):
            if source not in SOURCES:
                raise FacecastError(f"unknown source {source!r} (sources: {', '.join(SOURCES)})")
            source = SOURCES[source]
        self.spec = source
        self.host = host
        self.requested_port = source.default_port if port is None else port
        check_port(self.requested_port, "port")
        self.allow = None if allow is None else parse_allow(list(allow))
        self.stats = Stats()
        self.decoder = source.decoder()
        self.reconnect_delay = reconnect_delay
        self.follow = None if follow is None else str(follow)
        self.receive_buffer = receive_buffer
        self._followed: str | None = self.follow
        self.stats.following = self.follow or ""
        self._clock = StreamClock()
        self._buffer: deque[tuple[float, Frame]] = deque()
        self._capacity = capacity
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._sock: socket.socket | None = None
        self.port: int | None = None

    # -- life cycle

    def _bind(self, kind: int) -> socket.socket:
        try:
            infos = socket.getaddrinfo(self.host, self.requested_port, type=kind,
                                       flags=socket.AI_PASSIVE)  # fmt: skip
        except (OSError, UnicodeError) as e:
            raise FacecastError(
                f"cannot listen on {self.host!r}: {getattr(e, 'strerror', None) or e}"
            ) from None
        family, _, _, _, address = infos[0]
        s = socket.socket(family, kind)
        try:
            if kind == socket.SOCK_DGRAM:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.receive_buffer)
                try:
                    s.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
                    self.stats.kernel_drops = 0
                except OSError:
                    self.stats.kernel_drops = None
                self.stats.receive_buffer = s.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
            else:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(address)
        except OSError:
            s.close()
            raise
        return s

    def start(self) -> Receiver:
        """Open the socket (so ``port`` is known and errors surface here) and start the thread."""
        t = self.spec.transport
        try:
            if t == "udp":
                s = self._bind(socket.SOCK_DGRAM)
                target = self._run_udp
            elif t == "tcp-server":
                s = self._bind(socket.SOCK_STREAM)
                s.listen(MAX_CONNECTIONS)
                target = self._run_tcp_server
            elif t == "tcp-client":
                s, target = None, self._run_tcp_client
                self.port = self.requested_port
            else:
                raise FacecastError(f"source {self.spec.name} has no network transport")
        except OSError as e:
            raise FacecastError(
                f"cannot listen on {self.host}:{self.requested_port}: {e.strerror or e}"
            ) from e
        if s is not None:
            s.settimeout(0.1)
            self._sock, self.port = s, s.getsockname()[1]
        self._spawn(target, self.spec.name)
        _log.info("%s receiver on %s:%s (%s)", self.spec.name, self.host, self.port, t)
        return self

    def _spawn(self, target, name: str, *args) -> threading.Thread:
        th = threading.Thread(
            target=self._guarded, args=(target, *args), name=f"facecast-{name}", daemon=True
        )
        self._threads = [t for t in self._threads if t.is_alive()] + [th]
        th.start()
        return th

    def _guarded(self, target, *args) -> None:
        """Run a receive loop; anything it did not handle ends the receiver, loudly."""
        try:
            target(*args)
        except Exception as e:  # not a packet's fault (those are caught in _decode): a bug
            self._fail(f"{type(e).__name__}: {e}")

    def _fail(self, reason: str) -> None:
        if not self._stop.is_set() and not self.stats.failed:
            self.stats.failed = reason[:300]
            _log.error("%s receiver on port %s stopped: %s", self.spec.name, self.port, reason)
            self._stop.set()

    @property
    def failed(self) -> str:
        """Why the receiver stopped by itself ("" while it runs or after a normal stop)."""
        return self.stats.failed

    def stop(self) -> None:
        """Stop every thread and close the socket (idempotent)."""
        self._stop.set()
        for th in self._threads:
            th.join(timeout=5.0)
        self._threads = []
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
        if self.allow is None:
            return True
        a = _address(address)
        if a is not None and any(a in net for net in self.allow):
            return True
        self.stats.count(rejected=1)
        _per_packet.log(logging.INFO, "rejected", "%s is not allowed: its packets are dropped",
                        address)  # fmt: skip
        return False

    def _follows(self, key: str | None) -> bool:
        """Whether a frame of stream ``key`` is kept (the first key seen is followed)."""
        if key is None:
            return True
        with self._lock:
            if self._followed is None:
                self._followed = key
                self.stats.following = key[:100]
            if key == self._followed:
                return True
        self.stats.count(ignored=1)
        _per_packet.log(logging.INFO, "ignored", "stream %r ignored (following %r)", key[:100],
                        self._followed)  # fmt: skip
        return False

    def _push(self, frames: list[Frame], now: float) -> None:
        frames = [f for f in frames if self._follows(self.spec.stream_key(f))]
        if not frames:
            return
        with self._lock:
            for f in frames:
                f.source_time = self._clock.assign(f.source_time, now)
                if len(self._buffer) >= self._capacity:
                    self._buffer.popleft()
                    self.stats.drops += 1
                self._buffer.append((now, f))
                self.stats.note_frame(now, f.source_time)
            if self._clock.fallbacks != self.stats.time_fallbacks:
                n = self._clock.fallbacks
                _per_packet.log(logging.INFO, "clock", "%s: time stamps unusable, arrival time "
                                "used (%d so far)", self.spec.name, n)  # fmt: skip
            self.stats.time_fallbacks = self._clock.fallbacks

    def _decode(self, feed: _Feed, data: bytes, now: float) -> None:
        """Decode one packet or chunk; whatever it raises is counted against the packet."""
        try:
            frames = feed.decoder.frames(data)
        except StreamOutOfStep as e:
            self._push(e.frames, now)
            raise
        except DecodeError as e:
            self.stats.error(str(e))
            return
        except Exception as e:  # a decoder bug a packet triggered: the packet is rejected
            self.stats.error(f"undecodable packet ({type(e).__name__}: {e})")
            return
        finally:
            counts = feed.new_counts()
            if counts:
                errors = counts.pop("errors", 0)
                if errors:
                    self.stats.count(decode_errors=errors)
                    self.stats.last_error = str(getattr(feed.decoder, "last_error", ""))[:300]
                    _per_packet.log(logging.WARNING, "decode", "message rejected: %s",
                                    self.stats.last_error)  # fmt: skip
                self.stats.count(
                    bad_messages=counts.get("bad_messages", 0),
                    unknown_names=counts.get("unknown_count", 0),
                )
        self._push(frames, now)

    def _recv(self, sock: socket.socket, ancillary: bool) -> tuple[bytes, str]:
        if not ancillary:
            data, address = sock.recvfrom(65535)
            return data, address[0]
        data, anc, _flags, address = sock.recvmsg(65535, socket.CMSG_SPACE(4))
        for level, kind, payload in anc:
            if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(payload) >= 4:
                self.stats.kernel_drops = _U32.unpack_from(payload)[0]
        return data, address[0]

    def _run_udp(self) -> None:
        sock = self._sock
        feed = _Feed(self.decoder)
        by_sender = self.spec.follow == "sender"
        ancillary = self.stats.kernel_drops is not None
        while not self._stop.is_set():
            try:
                data, addr = self._recv(sock, ancillary)
            except TimeoutError:
                continue
            except OSError as e:
                self._fail(f"socket error: {e.strerror or e}")
                return
            now = time.time()
            if not self._accepts(addr):
                continue
            self.stats.count(packets=1, bytes=len(data))
            self.stats.last_sender = addr
            if by_sender and not self._follows(addr):
                continue
            self._decode(feed, data, now)

    def _serve_connection(self, conn: socket.socket, feed: _Feed, key: str | None = None) -> None:
        """Read one connection until it closes, goes idle or loses its framing."""
        conn.settimeout(0.1)
        self.stats.count(connections=1)
        idle_since = time.monotonic()
        while not self._stop.is_set():
            try:
                chunk = conn.recv(65536)
            except TimeoutError:
                if key is not None and time.monotonic() - idle_since > IDLE_TIMEOUT:
                    return  # a server never lets an idle connection hold a slot
                continue
            except OSError:
                return
            if not chunk:
                return
            idle_since = time.monotonic()
            self.stats.count(packets=1, bytes=len(chunk))
            if not self._follows(key):
                continue
            try:
                self._decode(feed, chunk, time.time())
            except StreamOutOfStep as e:  # the stream lost its framing: drop the connection
                self.stats.error(str(e))
                return

    def _connection(self, conn: socket.socket, key: str) -> None:
        try:
            with conn:
                self._serve_connection(conn, _Feed(self.spec.decoder()), key)
        finally:
            with self._lock:
                if self._followed == key and self.follow is None:
                    self._followed = None  # the next sender to connect is followed

    def _run_tcp_server(self) -> None:
        sock = self._sock
        while not self._stop.is_set():
            try:
                conn, address = sock.accept()
            except TimeoutError:
                continue
            except OSError as e:
                self._fail(f"socket error: {e.strerror or e}")
                return
            addr = address[0]
            busy = sum(t.is_alive() for t in self._threads) - 1  # the accept loop itself
            if not self._accepts(addr) or busy >= MAX_CONNECTIONS:
                if busy >= MAX_CONNECTIONS:
                    self.stats.count(rejected=1)
                conn.close()
                continue
            self.stats.last_sender = addr
            self._spawn(self._connection, f"{self.spec.name}-conn", conn, f"{addr}:{address[1]}")

    def _run_tcp_client(self) -> None:
        feed = _Feed(self.decoder)
        while not self._stop.is_set():
            try:
                conn = socket.create_connection((self.host, self.port), timeout=1.0)
            except OSError as e:
                self.stats.last_error = (
                    f"cannot connect to {self.host}:{self.port}: {e.strerror or e}"
                )
                _per_packet.log(logging.WARNING, "connect", "%s", self.stats.last_error)
                self._stop.wait(self.reconnect_delay)
                continue
            with conn:
                self.stats.last_sender = self.host
                if hasattr(self.decoder, "reset_stream"):
                    self.decoder.reset_stream()
                try:
                    if self.spec.hello:
                        conn.sendall(self.spec.hello)
                except OSError:
                    continue
                self._serve_connection(conn, feed)
            if not self._stop.is_set():
                self._stop.wait(self.reconnect_delay)
