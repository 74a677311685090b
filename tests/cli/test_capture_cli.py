"""``facecast record``, ``send``, ``listen``, ``export --raw`` and ``retarget`` of takes, end to end
in subprocesses over loopback."""

import csv
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.formats.framecsv import write_frames_csv
from facecast.frames import FrameBatch
from facecast.sources import faceshift as fs
from facecast.takes import load_take
from tests.conftest import wait_until_listening


def cli(*args):
    return [sys.executable, "-m", "facecast", *map(str, args)]


def run(*args, timeout=60):
    return subprocess.run(cli(*args), capture_output=True, text=True, timeout=timeout)


def free_port(kind=socket.SOCK_DGRAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def frames_csv(tmp_path):
    rng = np.random.default_rng(0)
    n = 120
    b = FrameBatch(time=np.arange(n) / 60, weights=rng.random((n, 52)), schema="arkit52")
    return write_frames_csv(b, tmp_path / "perf.csv"), b


@pytest.mark.parametrize(
    ("protocol", "source", "schema"),
    [
        ("livelinkface", "livelinkface", "livelinkface61"),
        ("vmc", "vmc", "arkit52"),
        ("faceshift-udp", "faceshift-udp", "faceshift51"),
        ("openseeface", "openseeface", "openseeface16"),
    ],
)
def test_record_what_send_streams(tmp_path, frames_csv, protocol, source, schema):
    path, batch = frames_csv
    port = free_port()
    take = tmp_path / "take.fctake"
    rec = subprocess.Popen(
        cli("record", "--source", source, "--port", port, "--frames", len(batch),
            "--duration", 30, "-o", take),
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    wait_until_listening(rec)
    r = run("send", path, "--protocol", protocol, "--port", port, "--rate", "real", "--speed", 4)
    assert r.returncode == 0, r.stderr
    _, err = rec.communicate(timeout=40)
    assert rec.returncode == 0, err
    assert (
        f"{len(batch)} frames ({schema}), 0 decode errors, 0 drops (+0 in the kernel), 0 rejected"
        in err
    )
    out = tmp_path / "raw.csv"
    r = run("export", take, "-o", out, "--raw")
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(out.open()))
    assert rows[0][:10] == [
        "time", "tracked", "head_qw", "head_qx", "head_qy", "head_qz",
        "eye_left_pitch", "eye_left_yaw", "eye_right_pitch", "eye_right_yaw",
    ]  # fmt: skip
    assert rows[0][10:] == list(get_schema(schema).channels) and len(rows) == 1 + len(batch)
    assert float(rows[-1][0]) == pytest.approx(batch.time[-1], abs=2e-3)
    # the raw CSV is a frame CSV: `take import` reads it back to the recorded frames
    r = run("take", "import", out, "-o", tmp_path / "back.fctake")
    assert r.returncode == 0, r.stderr
    rec_f, back = load_take(take).frames, load_take(tmp_path / "back.fctake").frames
    assert back.schema.id == schema and len(back) == len(rec_f)
    np.testing.assert_allclose(back.time, rec_f.time, atol=1e-6)
    np.testing.assert_allclose(back.weights, rec_f.weights, atol=1e-6)
    np.testing.assert_allclose(back.head_rotation, rec_f.head_rotation, atol=1e-6)
    np.testing.assert_allclose(back.eyes, rec_f.eyes, atol=1e-6)
    assert (back.tracked == rec_f.tracked).all()
    r = run("retarget", take, "-o", tmp_path / "rig.csv")
    assert r.returncode == 0 and f"{len(batch)} frames ({schema}" in r.stderr


def test_faceshift_tcp_record_asks_studio_for_names(tmp_path, frames_csv):
    path, batch = frames_csv
    port = free_port(socket.SOCK_STREAM)
    take = tmp_path / "fs.fctake"
    studio = subprocess.Popen(
        cli("send", path, "--protocol", "faceshift", "--port", port, "--rate", "max"),
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(1.2)
    r = run(
        "record",
        "--source",
        "faceshift",
        "--port",
        port,
        "--frames",
        len(batch),
        "--duration",
        20,
        "-o",
        take,
    )
    assert r.returncode == 0, r.stderr
    studio.communicate(timeout=30)
    assert studio.returncode == 0
    r = run("export", take, "-o", tmp_path / "fs.csv", "--raw")
    rows = list(csv.reader((tmp_path / "fs.csv").open()))
    col = rows[0].index("JawOpen")
    assert float(rows[1][col]) == pytest.approx(float(batch.column("jawOpen")[0]), abs=1e-6)


def test_retarget_accepts_fsb(tmp_path):
    names = get_schema("faceshift51").channels
    clip = fs.encode_names(names) + b"".join(
        fs.encode_tracking_state(
            40.0 * i, True, (0, 0, 0, 1), (0, 0, 0), np.full(51, 0.1), (0, 0, 0, 0)
        )
        for i in range(10)
    )
    (tmp_path / "c.fsb").write_bytes(clip)
    r = run("retarget", tmp_path / "c.fsb", "-o", tmp_path / "r.csv")
    assert r.returncode == 0 and "10 frames (faceshift51, 0 untracked)" in r.stderr


def test_listen_shows_a_live_view(tmp_path):
    port = free_port()
    proc = subprocess.Popen(cli("listen", "--source", "vmc", "--port", port, "--duration", 2.5),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    said = wait_until_listening(proc)
    assert said == f"listening to vmc on 127.0.0.1:{port} for 2.5 s\n"
    from pythonosc.udp_client import SimpleUDPClient

    c = SimpleUDPClient("127.0.0.1", port)
    for _ in range(30):
        c.send_message("/VMC/Ext/Blend/Val", ["JawOpen", 0.8])
        c.send_message("/VMC/Ext/Blend/Apply", [])
        time.sleep(0.01)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0
    assert "jawOpen 0.80" in out and "stopped: 30 frames, 0 decode errors" in out


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (
            ["record", "--source", "kinect", "--duration", "1", "-o", "x.fctake"],
            "unknown source 'kinect'",
        ),
        (["record", "--source", "vmc", "--duration", "nan", "-o", "x.fctake"], "--duration must"),
        (["record", "--source", "vmc", "--frames", "0", "-o", "x.fctake"], "--frames must"),
        (["record", "--source", "vmc", "--port", "70000", "-o", "x.fctake"], "outside 0..65535"),
        (["record", "--source", "vmc", "--allow", "", "-o", "x.fctake"], "empty entry"),
        (
            ["record", "--source", "vmc", "--allow", "no.such.host.invalid", "-o", "x.fctake"],
            "is not an address, a CIDR range or a known host name",
        ),
        (
            [
                "record",
                "--source",
                "vmc",
                "--listen-host",
                "no.such.host.invalid",
                "-o",
                "x.fctake",
            ],
            "cannot listen on 'no.such.host.invalid'",
        ),
        (["listen", "--source", "vmc", "--duration", "inf"], "--duration must"),
        (
            ["record", "--source", "mediapipe", "--video", "v.mp4", "-o", "x.fctake"],
            "v.mp4: no such video",
        ),
        (
            ["listen", "--source", "mediapipe", "--model", "m.task", "--video", "0"],
            "m.task: no such MediaPipe Face Landmarker model",
        ),
        (["export", "nope.fctake", "-o", "x.csv", "--raw"], "nope.fctake: no such take"),
        (["send", "nope.csv", "--protocol", "vmc"], "nope.csv: no such file"),
    ],
)
def test_capture_errors_are_one_line(tmp_path, args, expect):
    r = subprocess.run(cli(*args), capture_output=True, text=True, cwd=tmp_path, timeout=30)
    assert r.returncode == 1 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_record_with_nothing_arriving(tmp_path):
    r = run(
        "record",
        "--source",
        "livelinkface",
        "--port",
        free_port(),
        "--duration",
        0.5,
        "-o",
        tmp_path / "t.fctake",
    )
    assert r.returncode == 1 and "no frames received from livelinkface" in r.stderr
    assert not list(tmp_path.iterdir())


def test_record_never_replaces_a_take_without_force(tmp_path, frames_csv):
    """Issue 13 item 9: a take is unrepeatable; ``record -o`` onto an existing file is refused
    (before any socket opens) unless ``--force``, which then records over it."""
    path, batch = frames_csv
    take = tmp_path / "take.fctake"
    take.write_bytes(b"an earlier take")
    port = free_port()
    r = run("record", "--source", "livelinkface", "--port", port, "--frames", 5, "-o", take)
    assert r.returncode == 1 and "--force" in r.stderr and str(take) in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and take.read_bytes() == b"an earlier take"
    rec = subprocess.Popen(
        cli("record", "--source", "livelinkface", "--port", port, "--frames", len(batch),
            "--duration", 30, "-o", take, "--force"),
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    wait_until_listening(rec)
    r = run("send", path, "--protocol", "livelinkface", "--port", port, "--rate", "real",
            "--speed", 4)  # fmt: skip
    assert r.returncode == 0, r.stderr
    _, err = rec.communicate(timeout=40)
    assert rec.returncode == 0, err
    assert take.read_bytes()[:2] == b"PK"  # a real take (a zip) replaced the old bytes
