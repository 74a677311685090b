"""The soak test's sender, run as its own process: valid frames at RATE per second to every UDP
source at once, a hostile datagram to each after every HOSTILE_EVERY valid ones; prints what it
sent as JSON.

    python tests/transport/soak_sender.py SECONDS RATE source=port ...
"""

from __future__ import annotations

import json
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from tests.transport.hostile import CORPUS, hostile, valid

HOSTILE_EVERY = 100


def hostile_cycle(source: str) -> list[tuple[str, bytes]]:
    """(counter it must land in, datagram): the corpus cases of this source, junk, a truncation."""
    out = [(c["counted_in"], hostile(n)) for n, c in CORPUS.items() if c["source"] == source]
    good = valid(source, 1)
    return [*out, ("decode_errors", b"junk"), ("decode_errors", good[: len(good) - 3])]


def main() -> None:
    seconds, rate = float(sys.argv[1]), float(sys.argv[2])
    ports = dict(a.split("=") for a in sys.argv[3:])
    cycles = {s: hostile_cycle(s) for s in ports}
    sent = {s: {"valid": 0, "hostile": {}} for s in ports}
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    start = time.perf_counter()
    i = 0
    while True:
        due = start + i / rate
        now = time.perf_counter()
        if due - now > 0.0005:
            time.sleep(due - now)
        if now - start >= seconds:
            break
        i += 1
        for source, port in ports.items():
            sock.sendto(valid(source, i, fps=rate), ("127.0.0.1", int(port)))
            sent[source]["valid"] += 1
            if i % HOSTILE_EVERY == 0:
                counter, data = cycles[source][(i // HOSTILE_EVERY) % len(cycles[source])]
                sock.sendto(data, ("127.0.0.1", int(port)))
                h = sent[source]["hostile"]
                h[counter] = h.get(counter, 0) + 1
    sock.close()
    print(json.dumps({"sent": sent, "seconds": time.perf_counter() - start}))


if __name__ == "__main__":
    main()
