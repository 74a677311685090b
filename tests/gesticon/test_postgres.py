"""A team's Gesticon on a real PostgreSQL server (started by the tests on loopback): many writers
at once, a server crash in the middle of their writes, the command line and the configuration
file with a URL, an unreachable server."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from facecast.gesticon import Gesticon
from facecast.gesticon.library import GesticonError
from tests.gesticon.test_gesticon import baked_take

pytestmark = pytest.mark.xdist_group("postgres")  # one server for these tests

# Each writer opens the library itself (the first ones create the tables together: the
# migrations run under an advisory lock), then adds N clips named WHO-i with two tags each,
# and prints how many operations it retried.
WRITER = """
import sys
from facecast.gesticon import Gesticon
from facecast.takes import load_take
url, src, n, who = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
lib = Gesticon(url, retry_seconds=60)
take = load_take(src)
print("ready", flush=True)
for i in range(n):
    lib.add(take, f"{who}-{i}", "gesture", tags_=[who, f"n{i % 7}"], notes=f"{who} {i}")
print("retries", lib.retries, flush=True)
"""


def _writers(url, src, n, who, env=None):
    return [
        subprocess.Popen(
            [sys.executable, "-c", WRITER, url, str(src), str(n), w],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for w in who
    ]


def _expect_every_clip_once(url, who, n, take):
    lib = Gesticon(url)
    clips = lib.list()
    names = [c.name for c in clips]
    assert len(names) == len(set(names)) == len(who) * n  # nothing lost, nothing twice
    assert set(names) == {f"{w}-{i}" for w in who for i in range(n)}
    for c in clips:
        w, i = c.name.split("-")
        assert c.tags == (w, f"n{int(i) % 7}") and c.notes == f"{w} {i}"
    assert lib.integrity() == []
    got = lib.take(clips[-1].id)
    np.testing.assert_array_equal(got.curves.y, take.curves.y)


def test_four_processes_add_a_hundred_clips_each(pg_url, tmp_path):
    take = baked_take(30)
    src = take.save(tmp_path / "t.fctake")
    who = ["a", "b", "c", "d"]
    procs = _writers(pg_url, src, 100, who)  # on an empty database: they migrate together
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    _expect_every_clip_once(pg_url, who, 100, take)
    assert len(Gesticon(pg_url).search(tag="n3")) == 4 * len(range(3, 100, 7))


def test_a_server_crash_mid_write_loses_and_doubles_nothing(pg_server, pg_url, tmp_path):
    """Three writers are adding clips when the server is killed (an immediate shutdown: their
    sessions are cut mid-transaction) and started again a second later: they retry, and every
    clip is stored exactly once."""
    take = baked_take(30)
    src = take.save(tmp_path / "t.fctake")
    Gesticon(pg_url)  # the tables
    who, n = ["a", "b", "c"], 150
    procs = _writers(pg_url, src, n, who)
    for p in procs:
        assert p.stdout.readline().strip() == "ready"
    watcher = Gesticon(pg_url, retry_seconds=60)
    deadline = time.monotonic() + 120
    while len(watcher.list()) < 60 and time.monotonic() < deadline:
        time.sleep(0.05)
    stored_before = len(watcher.list())
    assert 60 <= stored_before < len(who) * n  # the crash comes in the middle of the writes
    pg_server.crash()
    time.sleep(1.0)
    pg_server.start()
    retries = 0
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        retries += int(out.split()[-1])
        assert "retrying" in err  # each writer saw the server go (one logged line per retry)
    assert retries >= len(who)
    _expect_every_clip_once(pg_url, who, n, take)


def test_the_command_line_and_the_configuration_file_take_a_url(pg_url, tmp_path):
    src = baked_take(60).save(tmp_path / "t.fctake")

    def run(*args, env=None):
        cmd = [sys.executable, "-m", "facecast", "gesticon", *map(str, args)]
        return subprocess.run(cmd, capture_output=True, text=True, env=env)

    r = run("add", src, "--name", "50%", "--tag", "demo", "--db", pg_url, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["name"] == "50%"
    run("add", src, "--name", "500", "--db", pg_url)
    r = run("search", "--text", "50%", "--db", pg_url, "--json")
    assert [c["name"] for c in json.loads(r.stdout)] == ["50%"]
    cfg = tmp_path / "cfg" / "facecast" / "config.toml"
    cfg.parent.mkdir(parents=True)
    cfg.write_text(f'[gesticon]\ndb = "{pg_url}"\n')
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "cfg")}
    env.pop("FACECAST_GESTICON", None)
    r = run("list", "--json", env=env)
    assert [c["name"] for c in json.loads(r.stdout)] == ["50%", "500"]
    r = run("check", env=env)
    assert r.returncode == 0 and "2 clip(s), no problem(s)" in r.stderr


def test_an_unreachable_server_is_one_line_after_the_retry_time(pg_server, tmp_path):
    port = pg_server.port + 1 if pg_server.port < 65535 else 1024
    url = f"postgresql://facecast:secret@127.0.0.1:{port}/none"
    env = {**os.environ, "FACECAST_GESTICON_RETRY": "1"}
    started = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "facecast", "gesticon", "list", "--db", url],
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 1 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert "cannot open the clip library" in last and "secret" not in r.stderr
    assert time.monotonic() - started < 30  # gave up after its second of retries
    with pytest.raises(GesticonError, match="not a database URL"):
        Gesticon("postgresql://u@h:notaport/db")
    with pytest.raises(GesticonError, match="not a database facecast can open"):
        Gesticon("nonsense://x")
    with pytest.raises(GesticonError, match=r"cannot open the clip library: .*resolve"):
        Gesticon("postgresql://u@no-such-host.invalid/db", retry_seconds=0)
    env["FACECAST_GESTICON_RETRY"] = "soon"
    r = subprocess.run(
        [sys.executable, "-m", "facecast", "gesticon", "list", "--db", url],
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 1 and "FACECAST_GESTICON_RETRY is a number of seconds" in r.stderr


def test_a_reader_during_the_writes_sees_whole_clips_only(pg_url, tmp_path):
    """Every clip a reader lists while others write has all its tags (each add is one
    transaction: no clip without its tags, on any backend that isolates transactions)."""
    src = baked_take(30).save(tmp_path / "t.fctake")
    Gesticon(pg_url)
    procs = _writers(pg_url, src, 80, ["a", "b"])
    lib = Gesticon(pg_url)
    seen: list[int] = []
    partial: list[str] = []
    done = threading.Event()

    def read():
        while not done.is_set():
            clips = lib.list()
            seen.append(len(clips))
            partial.extend(c.name for c in clips if len(c.tags) != 2)

    reader = threading.Thread(target=read)
    reader.start()
    try:
        for p in procs:
            _, err = p.communicate(timeout=300)
            assert p.returncode == 0, err
    finally:
        done.set()
        reader.join()
    assert partial == [] and len(seen) > 3 and seen == sorted(seen)
    assert len(lib.list()) == 160
