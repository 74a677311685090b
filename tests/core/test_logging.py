"""Issue 16 item 5: stdlib logging, rate-limited for per-packet events: a flood of bad packets is
counted in full but logged a few lines a second, with how many were left out."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import time

from facecast.log import RateLimited
from facecast.sources.transport import Receiver
from tests.conftest import ROOT
from tests.transport.hostile import send_all, valid, wait_for


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_rate_limit_keeps_a_burst_per_interval_and_says_what_it_left_out(caplog):
    clock = Clock()
    limited = RateLimited(logging.getLogger("facecast.test"), interval=1.0, burst=3, clock=clock)
    with caplog.at_level(logging.INFO, logger="facecast"):
        logged = [limited.log(logging.WARNING, "decode", "bad %d", i) for i in range(10)]
        assert logged == [True] * 3 + [False] * 7 and limited.left_out("decode") == 7
        assert limited.log(logging.INFO, "ignored", "other kind")  # its own budget
        clock.t = 1.0  # the next second: the first line says how many were left out
        assert limited.log(logging.WARNING, "decode", "bad %d", 10)
    lines = [r.getMessage() for r in caplog.records if r.name == "facecast.test"]
    assert lines == ["bad 0", "bad 1", "bad 2", "other kind",
                     "bad 10 (7 more like this left out)"]  # fmt: skip


def test_disabled_levels_cost_nothing_and_count_nothing(caplog):
    limited = RateLimited(logging.getLogger("facecast.quiet"), burst=1)
    with caplog.at_level(logging.WARNING, logger="facecast"):
        assert not limited.log(logging.DEBUG, "k", "x")
        assert limited.left_out("k") == 0


def test_a_flood_of_bad_packets_is_counted_in_full_and_logged_sparingly(caplog):
    bad = b"\x00" * 7  # not a Live Link Face packet
    stream = [valid("livelinkface", 0), *([bad] * 2000), valid("livelinkface", 1)]
    with caplog.at_level(logging.INFO, logger="facecast"), Receiver("livelinkface", port=0) as rx:
        t0 = time.monotonic()
        send_all(rx.port, stream)
        assert wait_for(lambda: rx.stats.packets >= len(stream))
        seconds = time.monotonic() - t0
    assert rx.stats.decode_errors == 2000 and rx.stats.frames == 2  # every one counted
    rejected = [r for r in caplog.records if "packet rejected" in r.getMessage()]
    assert 1 <= len(rejected) <= 3 * (int(seconds) + 2)  # a few lines a second, not 2000
    assert all(r.levelno == logging.WARNING for r in rejected)
    assert any("receiver on" in r.getMessage() for r in caplog.records)  # the start, at info


def test_the_cli_logs_at_the_level_asked(tmp_path):
    """FACECAST_LOG=info shows the clip library's migrations on stderr; unset, they are quiet."""
    take = ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv"  # baked in memory

    def run(db, **env):
        env = {k: v for k, v in os.environ.items() if k != "FACECAST_LOG"} | env
        return subprocess.run(
            [sys.executable, "-m", "facecast", "gesticon", "add", str(take), "--name", "x",
             "--db", str(db)], capture_output=True, text=True, env=env, cwd=tmp_path,
        )  # fmt: skip

    quiet = run(tmp_path / "a.sqlite")
    loud = run(tmp_path / "b.sqlite", FACECAST_LOG="info")
    assert quiet.returncode == loud.returncode == 0, loud.stderr
    assert "migration" not in quiet.stderr
    lines = [ln for ln in loud.stderr.splitlines() if "migration 1" in ln]
    assert lines and lines[0].startswith("facecast: INFO: facecast.gesticon.library: clip library")
