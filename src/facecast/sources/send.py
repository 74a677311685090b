"""Sending frames in a tracker protocol: the demo's tracker and the test peer of every receiver.

:func:`encode_frames` turns a FrameBatch into the protocol's packets (converting channels through
the schema tables); :func:`send_frames` streams them over a real socket, at the frames' own timing
(``rate="real"``) or as fast as possible (``rate="max"``).
"""

from __future__ import annotations

import math
import socket
import time
from dataclasses import dataclass

import numpy as np

from facecast.channels import conversion_matrix, get_schema
from facecast.checks import port as check_port
from facecast.checks import positive
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.sources import faceshift, livelinkface, openseeface, vmc
from facecast.sources.registry import SOURCES

__all__ = ["PROTOCOLS", "SendResult", "encode_frames", "send_frames"]

#: protocol → the receiving source it feeds (``facecast.sources.registry``), whose port it uses
_RECEIVER = {
    "faceshift": "faceshift",
    "faceshift-udp": "faceshift-udp",
    "livelinkface": "livelinkface",
    "vmc": "vmc",
    "openseeface": "openseeface",
}
#: protocol → (transport, default port): the port is the receiving source's own
PROTOCOLS = {
    p: ("udp" if SOURCES[r].transport == "udp" else "tcp", SOURCES[r].default_port)
    for p, r in _RECEIVER.items()
}


def _weights(batch: FrameBatch, schema: str) -> np.ndarray:
    if batch.schema.id == schema:
        return batch.weights
    return (batch.weights @ conversion_matrix(batch.schema, schema)).astype(np.float32)


def encode_frames(batch: FrameBatch, protocol: str) -> list[bytes]:
    """One packet (or message) per frame, in the protocol's byte format."""
    t = batch.time - (batch.time[0] if len(batch) else 0.0)
    if protocol in ("faceshift", "faceshift-udp"):
        w = _weights(batch, "faceshift51")
        q = batch.head_rotation
        return [
            faceshift.encode_tracking_state(
                1000.0 * t[i],
                bool(batch.tracked[i]),
                (q[i, 1], q[i, 2], q[i, 3], q[i, 0]),
                batch.head_translation[i],
                w[i],
                batch.eyes[i],
            )
            for i in range(len(batch))
        ]
    if protocol == "livelinkface":
        values = np.zeros((len(batch), 61), dtype=np.float32)
        if batch.schema.id == livelinkface.SCHEMA:
            values[:] = batch.weights
        else:
            values[:, :52] = _weights(batch, livelinkface.SCHEMA)[:, :52]
            values[:, 52:] = livelinkface.angles_from_pose(batch.head_rotation, batch.eyes)
        frames = t * 60.0
        return [
            livelinkface.encode_packet(
                values[i], math.floor(frames[i]), float(frames[i] % 1.0), (60, 1)
            )
            for i in range(len(batch))
        ]
    if protocol == "vmc":
        from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
        from pythonosc.osc_message import OscMessage

        w = _weights(batch, "arkit52")
        names = [n[0].upper() + n[1:] for n in get_schema("arkit52").channels]  # PerfectSync
        out = []
        for i in range(len(batch)):
            b = OscBundleBuilder(IMMEDIATELY)
            b.add_content(OscMessage(vmc.encode_time(float(t[i]))))
            w_, x, y, z = batch.head_rotation[i]
            px, py, pz = batch.head_translation[i]
            b.add_content(OscMessage(vmc.encode_bone("Head", (px, py, -pz), (-x, -y, z, w_))))
            for name, value in zip(names, w[i], strict=True):
                b.add_content(OscMessage(vmc.encode_blend(name, float(value))))
            b.add_content(OscMessage(vmc.encode_apply()))
            out.append(b.build().dgram)
        return out
    if protocol == "openseeface":
        w = _weights(batch, "openseeface16")
        q = batch.head_rotation
        return [
            openseeface.encode_record(
                float(batch.time[i]),
                blink=(1.0 - float(w[i, 1]), 1.0 - float(w[i, 0])),
                success=bool(batch.tracked[i]),
                quaternion=(q[i, 1], q[i, 2], q[i, 3], q[i, 0]),
                translation=tuple(batch.head_translation[i]),
                features=w[i, 2:],
            )
            for i in range(len(batch))
        ]
    raise FacecastError(f"unknown protocol {protocol!r} (protocols: {', '.join(PROTOCOLS)})")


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
