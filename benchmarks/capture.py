"""Capture benchmarks: decode throughput per protocol and receive-to-frame latency.

- decode: frames per second of each facecast decoder on pre-built packets, against a baseline in
  the same run that unpacks the same packet with one ``struct.unpack`` and no checks (the paper
  add-on's style); for VMC the baseline is python-osc parsing the same datagrams (facecast's
  bounded OSC parser replaced it, issue 13);
- latency: a separate sender process stamps each OpenSeeFace record with ``time.time()`` and sends
  it over loopback UDP at 60 and 1,000 frames/s; the latency is the time until the frame is
  available from the receiver's buffer (drained every 0.2 ms), p50 and p99.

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
from common import write_readme_block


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


def baseline(name: str, data: list[bytes], fmt: str | None) -> float:
    """Frames/s of a check-free single struct.unpack per packet."""
    if name == "livelinkface":
        n1 = struct.unpack_from(">i", data[0], 1)[0]
        n2 = struct.unpack_from(">i", data[0], 5 + n1)[0]
        fmt = f">Bi{n1}si{n2}sifiiB61f"
    elif name == "vmc":  # python-osc's own parser (OSC messages only, no frames)
        from pythonosc.osc_packet import OscPacket

        t = time.perf_counter()
        for p in data:
            _ = OscPacket(p).messages
        return len(data) / (time.perf_counter() - t)
    s = struct.Struct(fmt)
    t = time.perf_counter()
    for p in data:
        s.unpack_from(p, 0)
    return len(data) / (time.perf_counter() - t)


def decode_rate(data: list[bytes], factory) -> float:
    dec = factory()
    best = 0.0
    for _ in range(3):
        t = time.perf_counter()
        for p in data:
            dec.frames(p)
        best = max(best, len(data) / (time.perf_counter() - t))
    return best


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
