"""Receivers over real loopback sockets: no loss, allow-lists, overflow, TCP client and server."""

import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from facecast.frames import FrameBatch
from facecast.sources import faceshift as fs
from facecast.sources.livelinkface import encode_packet
from facecast.sources.record import record
from facecast.sources.transport import Receiver, send_frames
from facecast.takes import Take


def wait_for(cond, timeout=5.0):
    deadline = time.time() + timeout
    while not cond() and time.time() < deadline:
        time.sleep(0.01)
    return cond()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ramp(n, fps):
    """n frames whose JawOpen (index 17 of livelinkface61) encodes the frame index."""
    w = np.zeros((n, 61), dtype=np.float32)
    w[:, 17] = np.arange(n) / n
    w[:, 0] = (np.arange(n) % 100) / 100
    return FrameBatch(time=np.arange(n) / fps, weights=w, schema="livelinkface61")


def test_ten_thousand_frames_at_1000_per_second_are_all_recorded_in_order(tmp_path):
    n = 10_000
    batch = ramp(n, 1000.0)
    source = Take.from_frames(batch).save(tmp_path / "source.fctake")
    with Receiver("livelinkface", port=0) as rx:
        # the tracker is another process, as in real use: `facecast send` at the frames' timing
        sender = subprocess.Popen(
            [sys.executable, "-m", "facecast", "send", str(source), "--protocol", "livelinkface",
             "--port", str(rx.port), "--rate", "real"],
            stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        result = record(rx, tmp_path / "loss.fctake", frames=n, duration=60)
        _, err = sender.communicate(timeout=60)
    assert sender.returncode == 0, err
    assert result.frames == n
    take = result.take
    assert len(take) == n and rx.stats.drops == 0 and rx.stats.decode_errors == 0
    np.testing.assert_allclose(take.frames.weights[:, 17], np.arange(n) / n, atol=1e-7)
    np.testing.assert_allclose(take.frames.time, np.arange(n) / 1000.0, atol=1e-6)
    assert (np.diff(take.receive_time) >= 0).all()
    assert take.meta["stats"]["frames"] == n
    assert not (tmp_path / "loss.fctake.journal").exists()


def test_sender_outside_the_allow_list_is_ignored_and_counted():
    packet = encode_packet(np.zeros(61, np.float32))
    with Receiver("livelinkface", port=0, allow=["127.0.0.2"]) as rx:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # from 127.0.0.1
            for _ in range(3):
                s.sendto(packet, ("127.0.0.1", rx.port))
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.2", 0))
            s.sendto(packet, ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames == 1 and rx.stats.rejected == 3)
    assert rx.stats.packets == 1 and rx.stats.last_sender == "127.0.0.2"


def test_default_bind_is_loopback():
    with Receiver("vmc", port=0) as rx:
        assert rx._sock.getsockname()[0] == "127.0.0.1"


def test_bad_packets_are_counted_and_the_stream_goes_on():
    with (
        Receiver("livelinkface", port=0) as rx,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s,
    ):
        s.sendto(b"\x06garbage", ("127.0.0.1", rx.port))
        s.sendto(encode_packet(np.ones(61, np.float32)), ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames == 1)
    assert rx.stats.decode_errors == 1 and "device id length" in rx.stats.last_error


def test_ring_buffer_drops_the_oldest_and_counts():
    with (
        Receiver("livelinkface", port=0, capacity=10) as rx,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s,
    ):
        for i in range(25):
            s.sendto(encode_packet(np.full(61, i / 100, np.float32), i), ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames == 25)
        items = rx.drain()
    assert len(items) == 10 and rx.stats.drops == 15
    assert items[0][1].info["frame_number"] == 15


def test_faceshift_tcp_client_reconnects_to_studio():
    port = free_port()
    batch = FrameBatch(
        time=np.arange(50) / 60, weights=np.full((50, 51), 0.3), schema="faceshift51"
    )
    with Receiver("faceshift", port=port, reconnect_delay=0.1) as rx:
        for round_ in range(2):  # Studio goes away and comes back
            result = send_frames(batch, "faceshift", port, rate="max", accept_timeout=10)
            assert result.names_requested
            assert wait_for(lambda r=round_: rx.stats.frames == 50 * (r + 1))
    assert rx.stats.connections >= 2 and rx.stats.decode_errors == 0


def test_faceshift_tcp_server_accepts_a_sender():
    batch = FrameBatch(
        time=np.arange(30) / 60, weights=np.full((30, 51), 0.1), schema="faceshift51"
    )
    with Receiver("faceshift-tcp-server", port=0) as rx:
        send_frames(batch, "faceshift", rx.port, rate="max", mode="client")
        assert wait_for(lambda: rx.stats.frames == 30)
        items = rx.drain()
    assert items[0][1].schema == "faceshift51"


def test_out_of_step_tcp_stream_drops_the_connection():
    with Receiver("faceshift-tcp-server", port=0) as rx:
        with socket.create_connection(("127.0.0.1", rx.port)) as c:
            c.sendall(fs.HEADER.pack(33433, 1, 0x7FFFFFFF))
            assert wait_for(lambda: rx.stats.decode_errors == 1)
            time.sleep(0.2)
            with pytest.raises(OSError):
                for _ in range(50):  # the receiver closed its end
                    c.sendall(b"\x00" * 65536)
                    time.sleep(0.01)
