"""Take files and the recording journal, including a recording killed mid-take."""

import io
import os
import signal
import socket
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest

from facecast.errors import TakeError
from facecast.frames import FrameBatch
from facecast.sources.livelinkface import encode_packet
from facecast.takes import JournalWriter, Take, load_take, read_journal
from facecast.takes.journal import frame_dtype
from tests.conftest import wait_until_listening


def batch(n=20):
    rng = np.random.default_rng(0)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return FrameBatch(
        time=np.arange(n) / 60, weights=rng.random((n, 52)), schema="arkit52",
        tracked=rng.random(n) > 0.2, head_rotation=q, eyes=rng.uniform(-9, 9, (n, 4)),
        source={"format": "test"},
    )  # fmt: skip


def test_take_round_trip(tmp_path):
    b = batch()
    take = Take(b, b.time + 100.0, b.time + 1.7e9, {"performer": "A", "fps": 60})
    path = take.save(tmp_path / "a.fctake")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    assert "take.json" in names and "raw/weights.npy" in names
    again = load_take(path)
    np.testing.assert_array_equal(again.frames.weights, b.weights)
    np.testing.assert_array_equal(again.frames.tracked, b.tracked)
    np.testing.assert_array_equal(again.source_time, take.source_time)
    assert again.meta == {"performer": "A", "fps": 60} and again.frames.schema.id == "arkit52"


def test_take_bytes_are_the_file_and_read_back_without_a_file(tmp_path):
    b = batch()
    take = Take(b, b.time, b.time, {"performer": "B"})
    data = take.to_bytes()
    with (
        zipfile.ZipFile(take.save(tmp_path / "b.fctake")) as f,
        zipfile.ZipFile(io.BytesIO(data)) as m,
    ):
        assert f.namelist() == m.namelist()
        assert all(f.read(n) == m.read(n) for n in f.namelist())
    again = Take.from_bytes(data, "clip 7")
    np.testing.assert_array_equal(again.frames.weights, b.weights)
    assert again.meta == {"performer": "B"}
    with pytest.raises(TakeError, match="not a readable take") as e:
        Take.from_bytes(data[:100], "clip 7")
    assert "clip 7" in str(e.value)


def test_bad_take_files(tmp_path):
    with pytest.raises(TakeError, match="no such take"):
        load_take(tmp_path / "none.fctake")
    junk = tmp_path / "junk.fctake"
    junk.write_bytes(b"hello world")
    with pytest.raises(TakeError, match="not a take file"):
        load_take(junk)
    broken = tmp_path / "broken.fctake"
    broken.write_bytes(b"PK\x03\x04" + b"\x00" * 40)
    with pytest.raises(TakeError, match="not a readable take file"):
        load_take(broken)


def _records(n, start=0):
    rec = np.zeros(n, dtype=frame_dtype(52))
    rec["source_time"] = np.arange(start, start + n) / 60
    rec["receive_time"] = rec["source_time"] + 1000
    rec["tracked"] = True
    rec["weights"][:, 24] = np.arange(start, start + n) / 1000
    rec["head_rotation"][:, 0] = 1
    return rec


def test_journal_recovers_every_complete_record(tmp_path):
    path = tmp_path / "t.journal"
    with JournalWriter(path, "arkit52", {"performer": "B"}) as j:
        j.append(_records(10))
        j.flush()
        j.append(_records(5, 10))
    take = read_journal(path)
    assert len(take) == 15 and take.meta["performer"] == "B"
    assert take.meta["recovered_from_journal"] and not take.meta["journal_damaged_tail"]
    np.testing.assert_allclose(take.frames.weights[:, 24], np.arange(15) / 1000, atol=1e-7)
    data = path.read_bytes()
    path.write_bytes(data[:-7])  # a crash in the middle of the last record
    damaged = load_take(path)
    assert len(damaged) == 10 and damaged.meta["journal_damaged_tail"]


def test_killed_recording_leaves_a_journal_that_opens(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    out = tmp_path / "killed.fctake"
    proc = subprocess.Popen(
        [sys.executable, "-m", "facecast", "record", "--source", "livelinkface",
         "--port", str(port), "--duration", "60", "-o", str(out)],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        wait_until_listening(proc)
        sent = 0
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            start = time.time()
            while time.time() - start < 3.0:
                v = np.zeros(61, np.float32)
                v[17] = sent / 1000
                s.sendto(encode_packet(v, sent), ("127.0.0.1", port))
                sent += 1
                time.sleep(1 / 200)
        time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not out.exists()
    journal = tmp_path / "killed.fctake.journal"
    take = load_take(journal)
    assert take.frames.schema.id == "livelinkface61"
    # at most the last second is lost (the journal is synced twice a second)
    assert sent - 200 <= len(take) <= sent, (len(take), sent)
    jaw = take.frames.weights[:, 17]
    np.testing.assert_allclose(jaw, np.arange(len(take)) / 1000, atol=1e-6)
    assert os.path.getsize(journal) > 0
