"""Render Video and Judge Video as an animator clicks them: in a GUI Blender (Debian's 3.4, the
only one with a window these machines install; ``make test`` installs it with Xvfb and
xdotool) the operators run beside the interface, the panel shows their progress, Esc stops
them and a stopped render leaves nothing behind. The bpy wheels have no window: there the same
operators run to the end (``test_judge.py``, ``test_extension.py``)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from facecast.anim.ops import sampled_table
from facecast.demo.performance import six_emotions
from facecast.pipeline import bake_take
from facecast.takes import Take, load_take
from tests.blender.conftest import VERSIONS, require_assets

pytestmark = pytest.mark.xdist_group("blender-gui")
SCRIPT = Path(__file__).with_name("blender_gui_jobs.py")


def _tools() -> None:
    for tool in ("blender", "Xvfb", "xdotool"):
        if shutil.which(tool) is None:  # make test installs them (as root)
            pytest.skip(f"{tool} is not installed (make test installs blender, xvfb, xdotool)")
    if not VERSIONS["4.5"].exists():
        pytest.skip("the bpy 4.5 environment is not installed (make blender-env)")


def _others_judging(video: Path) -> list[str]:
    """Command lines of processes still judging ``video``."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            args = cmdline.read_bytes().split(b"\0")
        except OSError:
            continue
        if b"retrack" in args and str(video).encode() in args:
            found.append(b" ".join(args).decode(errors="replace"))
    return found


@pytest.fixture(scope="module")
def gui_run(tmp_path_factory):
    """One GUI Blender run of ``blender_gui_jobs.py`` under Xvfb; Esc pressed through the X
    server (as a key on the keyboard is: xdotool's XTEST) each time the script asks for it."""
    _tools()
    require_assets()
    tmp = tmp_path_factory.mktemp("gui")
    take = tmp / "take.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch.select(slice(0, 81))).save(take)
    bake_take(take, 30.0, "paper-fit")
    site = subprocess.run(
        [str(VERSIONS["4.5"]), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    (tmp / "tmp").mkdir()
    display = f":{200 + os.getpid() % 500}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x900x24"],
                            stderr=subprocess.DEVNULL)  # fmt: skip
    env = {**os.environ, "DISPLAY": display, "TMPDIR": str(tmp / "tmp")}
    out = tmp / "seen.json"
    cmd = ["blender", "--factory-startup", "--python", str(SCRIPT), "--", site, str(take),
           str(tmp / "v.mp4"), str(tmp / "stopped.mp4"), sys.executable, str(out)]  # fmt: skip
    said = []
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env=env)  # fmt: skip
        for line in proc.stdout:
            said.append(line)
            if line.startswith("PRESS ESC"):
                subprocess.run(["xdotool", "mousemove", "400", "300", "key", "Escape"], env=env,
                               check=True)  # fmt: skip
        proc.wait(timeout=600)
    finally:
        xvfb.terminate()
    if not out.exists():
        raise AssertionError("the GUI Blender wrote nothing:\n" + "".join(said)[-3000:])
    seen = json.loads(out.read_text())
    assert "error" not in seen, seen["error"]
    return {"seen": seen, "tmp": tmp, "take": take}


def _frame(status: str) -> int | None:
    m = re.fullmatch(r"Frame (\d+)/(\d+)(, \d+:\d\d left)?", status)
    return int(m[1]) if m else None


def test_render_video_runs_beside_the_interface(gui_run):
    """The panel's timer went on while Blender rendered, showing the frames done and the time
    left; the video holds every frame of the take (oracles: the core's sampling of the take and
    the frames imageio-ffmpeg decodes); a second job is refused while one runs."""
    import imageio_ffmpeg

    seen, tmp = gui_run["seen"], gui_run["tmp"]
    want = len(sampled_table(load_take(gui_run["take"]))[1])
    assert seen["render_click"] == ["RUNNING_MODAL"]
    statuses = [st for st, job in seen["render"] if job == "Render Video"]
    frames = [_frame(st) for st in statuses]
    assert None not in frames, statuses
    assert frames == sorted(frames) and len(set(frames)) >= 3 and max(frames) < want
    assert any(st.endswith(" left") for st in statuses)
    assert all(f"/{want}" in st for st in statuses)
    assert re.fullmatch(r"Rendered in \d+:\d\d", seen["render_status"])
    assert "Render Video is still running" in seen["judge_while_rendering"]
    reader = imageio_ffmpeg.read_frames(str(tmp / "v.mp4"))
    meta = next(reader)
    assert meta["size"] == (640, 480) and sum(1 for _ in reader) == want


def test_judge_video_runs_beside_the_interface(gui_run):
    """Judge Video in the Judge Python, polled from the panel: the report the panel keeps is
    the one ``facecast eval retrack --json`` gives for the same video, run here apart."""
    seen, tmp = gui_run["seen"], gui_run["tmp"]
    want = str(len(sampled_table(load_take(gui_run["take"]))[1]))
    assert seen["judge_click"] == ["RUNNING_MODAL"]
    statuses = [st for st, job in seen["judge"] if job]
    starting = [st for st in statuses if re.fullmatch(r"Judging, \d+ s", st)]
    judged = [re.fullmatch(r"Judged (\d+)/(\d+)(, \d+:\d\d left)?", st) for st in statuses]
    assert statuses[: len(starting)] == starting  # the seconds while MediaPipe starts, then
    counts = [int(m[1]) for m in judged[len(starting) :]]  # the frames judged, in order
    assert counts == sorted(counts) and all(m and m[2] == want for m in judged[len(starting) :])
    assert re.fullmatch(r"Judged in \d+ s", seen["judge_status"])
    cli = subprocess.run(
        [sys.executable, "-m", "facecast", "eval", "retrack", str(tmp / "v.mp4"), "--reference",
         str(gui_run["take"]), "--json", "--quiet"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    want = json.loads(cli.stdout)
    got = seen["judge_report"]
    assert got["frames"] == want["frames"] and got["detected"] == want["detected"] == 1.0
    assert got["mean_r"] == pytest.approx(want["mean_r"], abs=1e-9)
    assert got["channels"].keys() == want["channels"].keys()


def test_esc_stops_a_render_and_leaves_nothing(gui_run):
    """Esc (the key, through the X server) stops Blender's render job: the panel says after how
    many frames, and neither the video, nor a partial one, nor the frames are left (the error's
    whole line: ``test_cli_blender.py``)."""
    seen, tmp = gui_run["seen"], gui_run["tmp"]
    want = len(sampled_table(load_take(gui_run["take"]))[1])
    m = re.fullmatch(r"Stopped at (\d+)/(\d+)", seen["stopped_render_status"])
    assert m, seen["stopped_render_status"]
    assert 1 <= int(m[1]) < want and int(m[2]) == want
    assert not (tmp / "stopped.mp4").exists() and not list(tmp.glob(".stopped*"))
    assert [p.name for p in (tmp / "tmp").iterdir() if p.name.startswith("facecast")] == []


def test_esc_stops_the_judge_and_keeps_the_last_report(gui_run):
    """Esc stops Judge Video: the panel says so, the last judgement stays as it was, and the
    Judge Python's process is gone."""
    seen, tmp = gui_run["seen"], gui_run["tmp"]
    assert seen["stopped_judge_status"] == "Judging stopped"
    assert seen["stopped_judge_report"] == seen["judge_report"]
    assert _others_judging(tmp / "v.mp4") == []
