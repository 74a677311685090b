"""Soak: 60 s of valid frames at 1 kHz on every UDP source at once, interleaved with hostile
datagrams (the corpus, junk, truncations), sent by another process. Every valid frame arrives in
order where the kernel reports no drops, every hostile datagram is counted, resident memory stays
flat and no receiver thread outlives stop()."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from facecast.sources.transport import Receiver
from tests.transport.hostile import UDP_SOURCES, sequence

SECONDS = float(os.environ.get("FACECAST_SOAK_SECONDS", "60"))
RATE = 1000.0


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


def test_soak_every_udp_source_at_1khz_with_hostile_datagrams():
    receivers = {s: Receiver(s, port=0).start() for s in UDP_SOURCES}
    seen = {s: {"valid": 0, "time_claims": 0, "out_of_order": 0, "next": 1} for s in UDP_SOURCES}
    done = threading.Event()

    def consume():  # what a front end does: drain often, keep nothing
        while not done.is_set():
            for s, rx in receivers.items():
                for _, f in rx.drain():
                    (n,) = sequence(s, [f])
                    if n == 0:  # a hostile frame whose time claim was refused (its jaw is 0)
                        seen[s]["time_claims"] += 1
                        continue
                    if n < seen[s]["next"]:
                        seen[s]["out_of_order"] += 1
                    seen[s]["next"] = n + 1
                    seen[s]["valid"] += 1
            time.sleep(0.02)

    consumer = threading.Thread(target=consume)
    consumer.start()
    sender = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("soak_sender.py")), str(SECONDS), str(RATE),
         *(f"{s}={rx.port}" for s, rx in receivers.items())],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(5.0)  # warmed up: imports done, buffers allocated
    rss_start = rss_mb()
    out, err = sender.communicate(timeout=SECONDS + 60)
    assert sender.returncode == 0, err
    time.sleep(1.0)  # the last datagrams are drained
    done.set()
    consumer.join()
    rss_growth = rss_mb() - rss_start
    for rx in receivers.values():
        rx.stop()
    report = json.loads(out)["sent"]
    stats = {s: rx.stats.as_dict() for s, rx in receivers.items()}
    print(json.dumps({"rss_growth_mb": rss_growth, "seen": seen, "stats": stats}))
    for s, rx in receivers.items():
        st, sent = rx.stats, report[s]
        assert st.failed == "" and st.kernel_drops is not None, s
        assert seen[s]["out_of_order"] == 0, s
        if st.kernel_drops == 0:  # 0 valid frames lost where the kernel reports 0 drops
            assert seen[s]["valid"] == sent["valid"], (s, seen[s], sent)
        else:  # what the kernel dropped is reported, and accounts for every missing frame
            assert sent["valid"] - seen[s]["valid"] <= st.kernel_drops, (s, seen[s], sent)
        hostile = sent["hostile"]
        lost = st.kernel_drops
        assert st.decode_errors <= hostile.get("decode_errors", 0), s
        assert st.decode_errors + lost >= hostile.get("decode_errors", 0), s  # every one counted
        assert st.ignored + lost >= hostile.get("ignored", 0) >= st.ignored, s
        assert st.time_fallbacks + lost >= hostile.get("time_fallbacks", 0), s
        assert seen[s]["time_claims"] == st.time_fallbacks <= hostile.get("time_fallbacks", 0), s
        assert st.drops == 0, s
    assert rss_growth <= 10.0, rss_growth
    assert sum(report[s]["valid"] for s in UDP_SOURCES) >= 4 * RATE * SECONDS * 0.95
    assert not [t for t in threading.enumerate() if t.name.startswith("facecast-")]
