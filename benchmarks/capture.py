"""Capture benchmarks: decode throughput per protocol and receive-to-frame latency.

- decode: frames per second of each facecast decoder on pre-built packets, against a baseline in
  the same run that unpacks the same packet with one ``struct.unpack`` and no checks (the paper
  add-on's style); for VMC the baseline is python-osc parsing the same datagrams (facecast's
  bounded OSC parser replaced it, issue 13);
- latency: a separate sender process stamps each OpenSeeFace record with ``time.time()`` and sends
  it over loopback UDP at 60 and 1,000 frames/s; the latency is the time until the frame is
  available from the receiver's buffer (drained every 0.2 ms), p50 and p99.

Before timing, each decoder's frames are checked against the baseline's reading of the same
packets (the same blendshape values, bit for bit); both sides are timed best of 3.

Targets (issue 3): ≥ 100,000 frames/s decode for FaceShift and Live Link Face; p99 ≤ 2 ms at
1,000 frames/s. Usage: ``python benchmarks/capture.py [--write-readme]``.
"""

from __future__ import annotations

import argparse
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from facecast.frames import FrameBatch
from facecast.sources import openseeface as osf
from facecast.sources import vmc
from facecast.sources.encode import encode_frames
from facecast.sources.livelinkface import LiveLinkFaceDecoder
from facecast.sources.registry import FaceShiftDatagramDecoder
from facecast.sources.transport import Receiver

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best, write_readme_block


def packets(n: int):
    rng = np.random.default_rng(0)
    b = FrameBatch(time=np.arange(n) / 60, weights=rng.random((n, 52)), schema="arkit52")
    return {
        "faceshift": (
            encode_frames(b, "faceshift-udp"),
            FaceShiftDatagramDecoder,
            "<HHIH" + "HHIdB" + "HHI7f" + "HHII51f" + "HHI4f" + "HHIH",
        ),
        "livelinkface": (encode_frames(b, "livelinkface"), LiveLinkFaceDecoder, None),
        "vmc": (encode_frames(b, "vmc"), vmc.VMCDecoder, None),
        "openseeface": (
            encode_frames(b, "openseeface"),
            osf.OpenSeeFaceDecoder,
            "<di2f2fBf4f3f3f68f136f210f14f",
        ),
    }


def _baseline_format(name: str, data: list[bytes], fmt: str | None) -> str | None:
    if name == "livelinkface":
        n1 = struct.unpack_from(">i", data[0], 1)[0]
        n2 = struct.unpack_from(">i", data[0], 5 + n1)[0]
        return f">Bi{n1}si{n2}sifiiB61f"
    return fmt


def baseline_values(name: str, packet: bytes, fmt: str | None) -> np.ndarray:
    """The blendshape values the baseline reads from one packet (to check both sides agree)."""
    if name == "vmc":
        from pythonosc.osc_packet import OscPacket

        blend = [m.message.params[1] for m in OscPacket(packet).messages
                 if m.message.address == "/VMC/Ext/Blend/Val"]  # fmt: skip
        return np.array(blend, dtype=np.float32)
    v = struct.unpack_from(fmt, packet, 0)
    if name == "faceshift":  # header 4, info block 5, pose block 10, blend block 3 + count
        return np.array(v[23:74], dtype=np.float32)
    if name == "livelinkface":
        return np.array(v[-61:], dtype=np.float32)
    return np.array(v[-14:], dtype=np.float32)  # openseeface: the 14 features


def facecast_values(name: str, frame) -> np.ndarray:
    w = np.asarray(frame.weights, dtype=np.float32)
    return w[2:] if name == "openseeface" else w


def baseline(name: str, data: list[bytes], fmt: str | None) -> float:
    """Frames/s of a check-free single struct.unpack per packet (VMC: python-osc's parser),
    best of 3 runs as :func:`decode_rate` is."""
    if name == "vmc":  # python-osc's own parser (OSC messages only, no frames)
        from pythonosc.osc_packet import OscPacket

        def run():
            for p in data:
                _ = OscPacket(p).messages
    else:
        unpack = struct.Struct(_baseline_format(name, data, fmt)).unpack_from

        def run():
            for p in data:
                unpack(p, 0)

    return len(data) / best(run)


def decode_rate(data: list[bytes], factory) -> float:
    dec = factory()

    def run():
        for p in data:
            dec.frames(p)

    return len(data) / best(run)


def check_agree(name: str, data: list[bytes], factory, fmt: str | None) -> None:
    """facecast's frames carry the values the baseline reads, packet by packet (first 200)."""
    dec, fmt = factory(), _baseline_format(name, data, fmt)
    for p in data[:200]:
        (frame,) = dec.frames(p)
        ours, theirs = facecast_values(name, frame), baseline_values(name, p, fmt)
        assert ours.shape == theirs.shape and np.array_equal(ours, theirs), name


SENDER = """
import socket, sys, time
from facecast.sources.openseeface import encode_record
port, fps, n = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
start = time.perf_counter()
for i in range(n):
    while (d := start + i / fps - time.perf_counter()) > 0:
        time.sleep(d - 0.0005 if d > 0.001 else 0)
    s.sendto(encode_record(time.time(), 0), ("127.0.0.1", port))
"""


def latency(fps: float, seconds: float) -> tuple[float, float, int]:
    n = int(fps * seconds)
    lat = []
    with Receiver("openseeface", port=0) as rx:
        proc = subprocess.Popen([sys.executable, "-c", SENDER, str(rx.port), str(fps), str(n)])
        deadline = time.time() + seconds + 10
        while len(lat) < n and time.time() < deadline:
            now = time.time()
            lat += [now - f.source_time for _, f in rx.drain()]
            time.sleep(0.0002)
        proc.wait(timeout=10)
    ms = np.array(lat) * 1000
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99)), len(lat)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packets", type=int, default=20_000)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    head = (
        "| protocol | decode, frames/s | baseline: one struct.unpack, no checks (VMC: python-osc "
        "parsing the same datagrams) | ratio | target |"
    )
    lines = [head, "|---|---|---|---|---|"]
    for name, (data, factory, fmt) in packets(args.packets).items():
        check_agree(name, data, factory, fmt)
        rate = decode_rate(data, factory)
        base = baseline(name, data, fmt)
        target = "≥ 100,000" if name in ("faceshift", "livelinkface") else "—"
        ratio = "—" if base != base else f"{rate / base:.2f}×"
        base_s = "—" if base != base else f"{base:,.0f}"
        lines.append(f"| {name} | {rate:,.0f} | {base_s} | {ratio} | {target} |")
    lines += ["", "| rate | frames | latency p50 | latency p99 | target |", "|---|---|---|---|---|"]
    for fps in (60.0, 1000.0):
        p50, p99, n = latency(fps, args.seconds)
        target = "p99 ≤ 2 ms" if fps == 1000 else "—"
        lines.append(f"| {fps:,.0f} frames/s | {n} | {p50:.3f} ms | {p99:.3f} ms | {target} |")
    print("\n".join(lines))
    if args.write_readme:
        write_readme_block("capture", lines)


if __name__ == "__main__":
    main()
