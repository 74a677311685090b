"""Sending frames over a socket in a tracker protocol, at the frames' own timing (``rate="real"``)
or as fast as possible (``rate="max"``): the demo's tracker and the test peer of every receiver.
"""

from __future__ import annotations

import socket
import time
from dataclasses import dataclass

import numpy as np

from facecast.channels import get_schema
from facecast.checks import port as check_port
from facecast.checks import positive
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.sources import faceshift
from facecast.sources.encode import PROTOCOLS, encode_frames

__all__ = ["SendResult", "send_frames"]


@dataclass(frozen=True)
class SendResult:
    """What a send did."""

    frames: int
    seconds: float
    names_requested: bool = False


def _pace(times: np.ndarray, rate: str, speed: float = 1.0):
    start = time.perf_counter()
    for i, t in enumerate(times / speed):
        if rate == "real":
            while (delay := start + t - time.perf_counter()) > 0:
                # sleep most of the wait; the last half millisecond yields instead of spinning
                time.sleep(delay - 0.0005 if delay > 0.001 else 0)
        yield i


def send_frames(
    batch: FrameBatch,
    protocol: str,
    port: int | None = None,
    host: str = "127.0.0.1",
    rate: str = "real",
    mode: str = "server",
    accept_timeout: float = 30.0,
    speed: float = 1.0,
) -> SendResult:
    """Stream ``batch`` to a receiver.

    FaceShift over TCP acts as FaceShift Studio does (``mode="server"``: listen on ``port``, wait
    for one client, answer its blendshape-names request, stream) or connects to a facecast
    ``faceshift-tcp-server`` receiver (``mode="client"``, sending the names first). Every other
    protocol sends UDP datagrams to ``host:port``. ``speed`` scales the pacing of
    ``rate="real"`` (2 = twice as fast); the time stamps in the packets stay the frames' own.

    Raises
    ------
    FacecastError
        Unknown protocol or rate, no client within ``accept_timeout``, or a socket error.
    """
    if protocol not in PROTOCOLS:
        raise FacecastError(f"unknown protocol {protocol!r} (protocols: {', '.join(PROTOCOLS)})")
    positive(speed, "--speed")
    if rate not in ("real", "max"):
        raise FacecastError(f"rate must be real or max, not {rate!r}")
    transport, default_port = PROTOCOLS[protocol]
    port = default_port if port is None else check_port(port)
    packets = encode_frames(batch, protocol)
    times = batch.time - (batch.time[0] if len(batch) else 0.0)
    start = time.perf_counter()
    names_requested = False
    try:
        if transport == "udp":
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                for i in _pace(times, rate, speed):
                    s.sendto(packets[i], (host, port))
        elif mode == "client":
            with socket.create_connection((host, port), timeout=accept_timeout) as s:
                s.sendall(faceshift.encode_names(get_schema("faceshift51").channels))
                for i in _pace(times, rate, speed):
                    s.sendall(packets[i])
        elif mode == "server":
            with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as srv:
                srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                srv.bind((host, port))
                srv.listen(1)
                srv.settimeout(accept_timeout)
                try:
                    conn, _ = srv.accept()
                except TimeoutError:
                    raise FacecastError(
                        f"no client connected to {host}:{port} within {accept_timeout:g} s"
                    ) from None
                with conn:
                    conn.settimeout(1.0)
                    try:
                        request = conn.recv(64)
                    except TimeoutError:
                        request = b""
                    if faceshift.encode_command("send_blendshape_names") in request:
                        names_requested = True
                        conn.sendall(faceshift.encode_names(get_schema("faceshift51").channels))
                    start = time.perf_counter()
                    for i in _pace(times, rate, speed):
                        conn.sendall(packets[i])
        else:
            raise FacecastError(f"mode must be server or client, not {mode!r}")
    except OSError as e:
        raise FacecastError(f"cannot send to {host}:{port}: {e.strerror or e}") from e
    return SendResult(len(packets), time.perf_counter() - start, names_requested)
