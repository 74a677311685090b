"""Issue 13's regression cases over real loopback sockets: every hostile packet of the corpus is
rejected (or its claim refused) and counted, while every valid frame around it is kept, in order."""

import math
import os
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from facecast.errors import DecodeError, FacecastError
from facecast.live import LiveSession
from facecast.sources import faceshift as fs
from facecast.sources import openseeface as osf
from facecast.sources import osc, vmc
from facecast.sources.frame import Frame
from facecast.sources.livelinkface import encode_packet
from facecast.sources.record import record
from facecast.sources.registry import SourceSpec
from facecast.sources.transport import Receiver
from facecast.takes import load_take
from tests.conftest import wait_until_listening
from tests.transport.hostile import (
    CORPUS,
    hostile,
    send_all,
    sequence,
    valid,
    wait_for,
)

UDP_CASES = [n for n, c in CORPUS.items() if c["source"] != "faceshift-tcp-server"]


@pytest.mark.parametrize("name", UDP_CASES)
def test_each_hostile_datagram_is_counted_and_the_valid_frames_around_it_are_kept(name):
    case = CORPUS[name]
    source, counter = case["source"], case["counted_in"]
    bad = hostile(name)
    stream, expect = [], []
    for i in range(400):  # a hostile datagram after every 50 valid frames: 7 in all
        stream.append(valid(source, i))
        expect.append(i)
        if i % 50 == 49 and i < 399:
            stream.append(bad)
            if counter == "time_fallbacks":  # a whole frame whose time is refused: kept (jaw 0)
                expect.append(0)
    with Receiver(source, port=0) as rx:
        t0 = time.time()
        send_all(rx.port, stream)
        assert wait_for(lambda: rx.stats.frames >= len(expect) and rx.stats.packets >= len(stream))
        time.sleep(0.1)
        items = rx.drain()
        span = time.time() - t0
    s = rx.stats
    assert s.failed == "" and s.kernel_drops == 0
    assert sequence(source, [f for _, f in items]) == expect  # nothing lost, in order
    assert getattr(s, counter) == 7, s.as_dict()  # every hostile one counted where it belongs
    times = np.array([f.source_time for _, f in items])
    assert (np.diff(times) > 0).all()
    assert times[-1] - times[0] < 400 / 60 + span + 1  # never stretched by a packet's claim
    assert math.isfinite(s.jitter_ms)


def test_the_corpus_vmc_bundle_that_hung_python_osc_is_rejected_by_the_bounded_parser():
    with pytest.raises(DecodeError, match="element size -8"):
        osc.parse(hostile("vmc_bundle_negative_size"))
    with pytest.raises(DecodeError, match="nested deeper"):
        osc.parse(hostile("vmc_bundle_nested_40"))
    # the parser reads what python-osc writes (the peers' library), bundles included
    assert osc.parse(valid("vmc", 3))[1] == (vmc.BLEND_VAL, ["JawOpen", 3 / (1 << 20)])


def test_faceshift_tcp_resync_keeps_every_whole_frame_before_the_bad_header():
    with Receiver("faceshift-tcp-server", port=0) as rx:
        with socket.create_connection(("127.0.0.1", rx.port)) as c:
            c.sendall(hostile("faceshift_tcp_100_frames_then_huge_header"))  # one write
            assert wait_for(lambda: rx.stats.decode_errors == 1)
        assert wait_for(lambda: rx.stats.frames == 100)
        items = rx.drain()
    from facecast.channels import get_schema

    at = get_schema(items[0][1].schema).index["JawOpen"]
    jaw = [round(float(f.weights[at]) * 100) for _, f in items]  # JawOpen carries i / 100
    assert jaw == list(range(100)) and "out of step" in rx.stats.last_error


def _faceshift_stream(n: int, start: int = 0) -> bytes:
    return fs.encode_names(["JawOpen"]) + b"".join(
        fs.encode_tracking_state(i * 16.0, True, (0, 0, 0, 1), (0, 0, 0), [i / 1000],
                                 (0, 0, 0, 0))
        for i in range(start, start + n)
    )  # fmt: skip


def test_an_idle_tcp_connection_blocks_no_other_sender_and_extras_are_refused(monkeypatch):
    from facecast.sources.transport import receiver as rmod

    monkeypatch.setattr(rmod, "IDLE_TIMEOUT", 1.0)
    with Receiver("faceshift-tcp-server", port=0) as rx:
        idle = [socket.create_connection(("127.0.0.1", rx.port)) for _ in range(3)]
        with socket.create_connection(("127.0.0.1", rx.port)) as c:
            c.sendall(_faceshift_stream(50))
            assert wait_for(lambda: rx.stats.frames == 50, 5)  # not after the idle ones
        assert rx.stats.ignored == 0 and rx.stats.following.startswith("127.0.0.1:")
        # four connections were open at once (the limit); a fifth is refused and counted
        busy = [socket.create_connection(("127.0.0.1", rx.port)) for _ in range(4)]
        assert wait_for(lambda: rx.stats.rejected >= 1)
        # idle connections are closed after IDLE_TIMEOUT, so their slots free up
        assert wait_for(lambda: sum(t.is_alive() for t in rx._threads) == 1, 5)
        with socket.create_connection(("127.0.0.1", rx.port)) as c:
            c.sendall(_faceshift_stream(10, 50))
            assert wait_for(lambda: rx.stats.frames == 60, 5)
        for s in idle + busy:
            s.close()
    assert not any(t.is_alive() for t in rx._threads)


def test_vmc_unknown_names_are_counted_but_not_kept_without_bound():
    d = vmc.VMCDecoder()
    for i in range(3000):
        d.frames(vmc.encode_blend(f"Invented{i:05d}" + "x" * 200, 0.5))
    assert d.unknown_count == 3000 and len(d.unknown_names) == vmc.MAX_UNKNOWN_NAMES
    assert max(len(n) for n in d.unknown_names) <= 64


def test_a_vmc_sender_inventing_names_over_loopback_cannot_grow_memory():
    from tests.transport.test_soak import rss_mb

    with Receiver("vmc", port=0) as rx:
        send_all(rx.port, [valid("vmc", 1)])
        assert wait_for(lambda: rx.stats.frames == 1)
        before = rss_mb()
        names = (vmc.encode_blend(f"N{i:06d}" + "x" * 1000, 0.5) for i in range(20_000))
        send_all(rx.port, names)  # made one at a time: the test itself keeps none of them
        send_all(rx.port, [valid("vmc", 2)])
        assert wait_for(lambda: rx.stats.frames == 2)
        grown = rss_mb() - before
        kept = len(rx.decoder.unknown_names)
    assert kept == vmc.MAX_UNKNOWN_NAMES and rx.stats.unknown_names == 20_000
    assert grown < 5.0  # the 20,000 names (20 MB of them) are counted, not kept


def _llf(i: int, subject: str) -> bytes:
    w = np.zeros(61, np.float32)
    w[17] = i / 1000
    return encode_packet(w, frame_number=i, subject=subject)


@pytest.mark.parametrize(("follow", "kept"), [(None, "A"), ("B", "B")])
def test_live_link_face_follows_one_subject_and_counts_the_others(follow, kept):
    with Receiver("livelinkface", port=0, follow=follow) as rx:
        send_all(rx.port, [_llf(i, "AB"[i % 2]) for i in range(200)])
        assert wait_for(lambda: rx.stats.frames + rx.stats.ignored == 200)
        items = rx.drain()
    assert {f.info["subject"] for _, f in items} == {kept}
    assert len(items) == 100 and rx.stats.ignored == 100 and rx.stats.following == kept


def test_openseeface_stray_face_is_counted_and_the_face_can_be_chosen():
    stray = hostile("openseeface_stray_face")  # face 9, sent first
    stream = [stray] + [valid("openseeface", i) for i in range(200)]
    with Receiver("openseeface", port=0) as rx:  # default: the first seen, the others counted
        send_all(rx.port, stream)
        assert wait_for(lambda: rx.stats.frames + rx.stats.ignored == 201)
    assert rx.stats.following == "9" and rx.stats.ignored == 200  # loud, not `0 drops`
    with Receiver("openseeface", port=0, follow="0") as rx:
        send_all(rx.port, stream)
        assert wait_for(lambda: rx.stats.frames == 200)
        items = rx.drain()
    assert rx.stats.ignored == 1 and sequence("openseeface", [f for _, f in items]) == list(
        range(200)
    )


def test_vmc_follows_one_sender_address():
    with Receiver("vmc", port=0) as rx:
        with (
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a,
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b,
        ):
            b.bind(("127.0.0.2", 0))
            for i in range(100):
                a.sendto(valid("vmc", i), ("127.0.0.1", rx.port))
                b.sendto(valid("vmc", 10_000 + i), ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames + rx.stats.ignored == 200)
        items = rx.drain()
    assert sequence("vmc", [f for _, f in items]) == list(range(100))
    assert rx.stats.ignored == 100 and rx.stats.following == "127.0.0.1"


def test_kernel_drops_under_a_burst_are_measured():
    n = 20_000
    with Receiver("livelinkface", port=0, receive_buffer=8192) as rx:
        packets = [valid("livelinkface", i) for i in range(n)]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for p in packets:  # as fast as the sender can: the small buffer overflows
                s.sendto(p, ("127.0.0.1", rx.port))
            time.sleep(0.5)  # the buffer empties; the next datagram brings the drop count
            s.sendto(valid("livelinkface", n), ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames + (rx.stats.kernel_drops or 0) >= n + 1)
        time.sleep(0.2)
    s = rx.stats
    assert s.kernel_drops > 0 and s.frames + s.kernel_drops == n + 1  # every datagram accounted


def test_a_socket_failure_ends_the_recording_loudly_and_keeps_the_frames_before_it(tmp_path):
    with Receiver("livelinkface", port=0) as rx:
        send_all(rx.port, [valid("livelinkface", i) for i in range(30)])
        assert wait_for(lambda: rx.stats.frames == 30)
        import threading

        def break_socket():
            time.sleep(0.3)
            rx._sock.close()  # not a packet's fault: the socket goes away under the receiver

        threading.Thread(target=break_socket).start()
        with pytest.raises(FacecastError, match="receiver failed: socket error") as e:
            record(rx, tmp_path / "t.fctake", duration=20)
    assert "30 frames before it were written" in str(e.value)
    assert len(load_take(tmp_path / "t.fctake")) == 30 and rx.failed


def test_a_decoder_bug_is_counted_against_the_packet_and_the_stream_goes_on():
    class Fragile:
        def frames(self, data):
            if data == b"boom":
                raise ZeroDivisionError("a bug a packet found")
            return [Frame("arkit52", np.zeros(52, np.float32), source_time=float(data[0]))]

    spec = SourceSpec("fragile", "udp", 0, Fragile, "a decoder with a bug")
    with Receiver(spec, port=0) as rx:
        send_all(rx.port, [bytes([1]), b"boom", bytes([2])])
        assert wait_for(lambda: rx.stats.frames == 2)
    assert rx.stats.decode_errors == 1 and "ZeroDivisionError" in rx.stats.last_error
    assert rx.failed == ""


def test_a_1e308_timestamp_neither_crashes_the_statistics_nor_the_live_session(tmp_path):
    session = LiveSession("faceshift-udp", port=0, mapping="auto").start()
    try:
        session.start_recording(tmp_path / "fs.fctake")
        stream = [valid("faceshift-udp", i) for i in range(20)]
        stream.insert(10, hostile("faceshift_udp_timestamp_1e308"))
        send_all(session.receiver.port, stream)
        assert wait_for(lambda: session.receiver.stats.frames == 21)
        pose = session.poll()
        assert math.isfinite(pose.stats["jitter_ms"]) and pose.stats["time_fallbacks"] == 1
        take = session.stop_recording()
    finally:
        session.stop()
    assert len(take) == 21 and take.frames.time[-1] < 5.0
    assert not any(t.is_alive() for t in session.receiver._threads)


def test_rate_zero_and_huge_frame_numbers_cannot_stretch_a_take_so_it_bakes(tmp_path):
    from facecast.anim.bake import bake

    stream = [valid("livelinkface", i) for i in range(120)]
    stream[60:60] = [hostile("livelinkface_rate_0_0"), hostile("livelinkface_frame_2_31")]
    with Receiver("livelinkface", port=0) as rx:
        import threading

        threading.Timer(0.3, send_all, (rx.port, stream)).start()
        result = record(rx, tmp_path / "t.fctake", frames=122, duration=20)
    take = result.take
    assert result.stats["time_fallbacks"] == 2 and take.frames.time[-1] < 5.0
    baked = bake(take, "paper-fit", fps=30)  # 402 GiB once; now a few frames
    assert len(baked.frames) < 150 and len(take) == 122


def test_pylivelinkface_duplicate_timecodes_fall_back_to_arrival_in_order():
    from pylivelinkface import FaceBlendShape, PyLiveLinkFace

    peer = PyLiveLinkFace(name="peer", uuid="12345678-1234-1234-1234-123456789abc", fps=60)
    with Receiver("livelinkface", port=0) as rx:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for i in range(120):  # its timecode is the wall clock's frame: many frames share one
                peer.set_blendshape(FaceBlendShape.EyeBlinkLeft, 1.0 if i % 10 == 0 else 0.0,
                                    no_filter=True)  # fmt: skip
                s.sendto(peer.encode(), ("127.0.0.1", rx.port))
                time.sleep(0.002)
        assert wait_for(lambda: rx.stats.frames == 120)
        items = rx.drain()
    blink = [i for i, (_, f) in enumerate(items) if f.weights[0] > 0.5]
    times = np.array([f.source_time for _, f in items])
    assert blink == list(range(0, 120, 10))  # the blinks stay on their own frames
    assert (np.diff(times) > 0).all() and rx.stats.time_fallbacks > 0


def test_ipv6_loopback_and_allow_lists_with_ranges_and_names():
    with Receiver("livelinkface", port=0, host="::1") as rx:
        send_all(rx.port, [valid("livelinkface", i) for i in range(5)], host="::1")
        assert wait_for(lambda: rx.stats.frames == 5)
    with Receiver("livelinkface", port=0, allow=["127.0.0.0/30", "localhost"]) as rx:
        for src in ("127.0.0.1", "127.0.0.2", "127.0.0.5"):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind((src, 0))
                s.sendto(valid("livelinkface", 1), ("127.0.0.1", rx.port))
        assert wait_for(lambda: rx.stats.frames == 2 and rx.stats.rejected == 1)
    with pytest.raises(FacecastError, match="empty entry"):
        Receiver("vmc", port=0, allow=["127.0.0.1", " "])
    with pytest.raises(FacecastError, match=r"outside 0\.\.65535"):
        Receiver("vmc", port=70000)


def test_live_session_counts_frames_of_another_schema(tmp_path):
    class TwoSchemas:
        def frames(self, data):
            schema, k = ("arkit52", 52) if data[0] == 0 else ("livelinkface61", 61)
            return [Frame(schema, np.zeros(k, np.float32), source_time=float(data[1]))]

    spec = SourceSpec("two", "udp", 0, TwoSchemas, "two schemas on one port")
    session = LiveSession(spec, port=0, mapping="auto")
    session.start()
    try:
        session.start_recording(tmp_path / "two.fctake")
        send_all(session.receiver.port, [bytes([0, i]) for i in range(5)] + [bytes([1, 9])])
        assert wait_for(lambda: session.receiver.stats.frames == 6)
        take = session.stop_recording()
    finally:
        session.stop()
    assert len(take) == 5 and session.other_schema == 1
    assert take.meta["other_schema_frames"] == 1


# -- the command line


def _cli(*args):
    return [sys.executable, "-m", "facecast", *map(str, args)]


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_record_until_stopped_writes_the_take_on_sigterm_or_ctrl_c(tmp_path, sig):
    import signal

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    take = tmp_path / "t.fctake"
    proc = subprocess.Popen(_cli("record", "--source", "livelinkface", "--port", port, "-o", take),
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    said = wait_until_listening(proc)
    send_all(port, [valid("livelinkface", i) for i in range(40)])
    time.sleep(0.5)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=20)
    err = said + err
    assert proc.returncode == 0, err
    assert f"stopped by {sig}: 40 frames" in err and str(take) in err
    assert len(load_take(take)) == 40 and not take.with_name("t.fctake.journal").exists()


def test_listen_shows_markup_in_a_packet_as_text(tmp_path):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proc = subprocess.Popen(_cli("listen", "--source", "vmc", "--port", port, "--duration", 3),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "COLUMNS": "200"})  # fmt: skip
    wait_until_listening(proc)
    send_all(port, [valid("vmc", 1), hostile("vmc_markup_name_inf"), valid("vmc", 2)])
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "'[/x]'" in out and "stopped: 2 frames, 1 decode errors" in out


def test_a_clip_named_like_markup_lists_as_itself(tmp_path):
    from facecast.gesticon import Gesticon
    from facecast.pipeline import bake_take
    from facecast.sources.frame import frames_to_batch
    from facecast.takes import Take

    frames = [Frame("arkit52", np.zeros(52, np.float32), source_time=i / 30) for i in range(10)]
    take = Take.from_frames(frames_to_batch(frames)).save(tmp_path / "t.fctake")
    db = tmp_path / "g.db"
    Gesticon(db, create=True).add(bake_take(take), name="[/x] [bold]", category="emotion")
    r = subprocess.run(_cli("gesticon", "list", "--db", db), capture_output=True, text=True,
                       env={**os.environ, "COLUMNS": "200"})  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "[/x] [bold]" in r.stdout


def test_osf_encode_is_consistent_with_corpus():  # the corpus is what the spec says it is
    (rec,) = osf.decode_datagram(hostile("openseeface_stray_face"))
    assert int(rec["face_id"]) == 9
