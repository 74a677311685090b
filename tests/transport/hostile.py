"""Valid frames that carry their sequence number, per UDP source, and the hostile corpus
(tests/data/hostile, written by tools/make_hostile_corpus.py): shared by the hostile-input and
soak tests."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import numpy as np

from facecast.channels import get_schema
from facecast.sources import faceshift as fs
from facecast.sources import openseeface as osf
from facecast.sources import vmc
from facecast.sources.livelinkface import encode_packet

CORPUS_DIR = Path(__file__).resolve().parents[1] / "data" / "hostile"
CORPUS = json.loads((CORPUS_DIR / "corpus.json").read_text())
UDP_SOURCES = ("livelinkface", "vmc", "openseeface", "faceshift-udp")
_JAW = {
    "livelinkface": get_schema("livelinkface61").index["JawOpen"],
    "vmc": get_schema("arkit52").index["jawOpen"],
    "openseeface": 2,  # the first feature
    "faceshift-udp": 0,
}
SCALE = 1 << 20  # a sequence number in [0, SCALE) is exact in float32 once divided by SCALE


def hostile(name: str) -> bytes:
    return (CORPUS_DIR / f"{name}.bin").read_bytes()


def valid(source: str, i: int, fps: float = 60.0) -> bytes:
    """Datagram ``i`` of a valid stream: the jaw carries ``i / SCALE``, the time ``i / fps``."""
    v = i / SCALE
    if source == "livelinkface":
        w = np.zeros(61, np.float32)
        w[_JAW[source]] = v
        return encode_packet(w, frame_number=i, rate=(int(fps), 1), subject="iPhone")
    if source == "vmc":
        from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
        from pythonosc.osc_message import OscMessage

        b = OscBundleBuilder(IMMEDIATELY)
        for msg in (vmc.encode_time(i / fps), vmc.encode_blend("JawOpen", v), vmc.encode_apply()):
            b.add_content(OscMessage(msg))
        return b.build().dgram
    if source == "openseeface":
        f = np.zeros(14, np.float32)
        f[0] = v
        return osf.encode_record(1000.0 + i / fps, face_id=0, features=f)
    if source == "faceshift-udp":
        c = np.zeros(51, np.float32)
        c[0] = v
        return fs.encode_tracking_state(1000.0 * i / fps, True, (0, 0, 0, 1), (0, 0, 0), c,
                                        (0, 0, 0, 0))  # fmt: skip
    raise KeyError(source)


def sequence(source: str, frames) -> list[int]:
    """The sequence numbers carried by received frames."""
    return [round(float(f.weights[_JAW[source]]) * SCALE) for f in frames]


def send_all(port: int, datagrams, pace: int = 50, host: str = "127.0.0.1") -> None:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_DGRAM) as s:
        for k, d in enumerate(datagrams):
            s.sendto(d, (host, port))
            if k % pace == pace - 1:
                time.sleep(0.002)


def wait_for(cond, timeout: float = 10.0) -> bool:
    deadline = time.time() + timeout
    while not cond() and time.time() < deadline:
        time.sleep(0.01)
    return cond()
