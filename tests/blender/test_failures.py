"""Issue 16 item 5 in the extension: a user's error is one report and a cancelled operator; a
bug is not swallowed (Blender raises it with the traceback); a search of a mistyped library path
creates nothing; a bug in a headless job shows its traceback to the caller."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from facecast.blenderjob import run_job
from facecast.errors import FacecastError
from tests.blender.conftest import blender_jobs_of, require_assets
from tests.conftest import running


def test_user_errors_are_reported_and_bugs_surface(blender, tmp_path):
    out = blender("blender_failures.py", {})
    assert out["user_error"]["raised"] == (
        "Error: /nonexistent/folder/library.sqlite: no such clip library (add a clip to create "
        "it)\n"
    )
    bug = out["bug"]["raised"]
    assert "Traceback" in bug and "KeyError: 'a bug in the operator'" in bug


def test_a_bug_in_a_headless_job_shows_its_traceback(blender, tmp_path, monkeypatch, capfd):
    require_assets()
    from facecast.demo.performance import six_emotions
    from facecast.pipeline import bake_take
    from facecast.takes import Take

    batch, _ = six_emotions()
    take = tmp_path / "t.fctake"
    Take.from_frames(batch.select(slice(0, 60))).save(take)
    bake_take(take)
    monkeypatch.setenv("FACECAST_BLENDER_PYTHON", str(blender.python))
    # a size the CLI would have refused reaches the job: a bug in the caller, not user input
    with pytest.raises(FacecastError, match="internal error in the Blender job"):
        run_job({"take": str(take), "size": "not a size", "still": str(tmp_path / "s.png")})
    assert "Traceback" in capfd.readouterr().err
    assert not (tmp_path / "s.png").exists()
    # a user's error stays one line with no traceback
    proc = subprocess.run(
        [str(blender.python), "-m", "facecast_blender.headless"],
        input=json.dumps({"take": str(tmp_path / "missing.fctake")}),
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith("error: ")


PARENT = """
import sys
from facecast.app import render_parts
render_parts([(sys.argv[1], sys.argv[2], (0, 299))], size=(160, 120))
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc")
def test_a_job_stops_when_the_process_that_started_it_is_killed(blender, tmp_path):
    """A caller killed with SIGKILL (a batch worker lost mid-render) takes its Blender job with
    it: the job stops within seconds, mid-sequence, and moves no frames into place, where it
    used to render the rest and move its folder back in after others had cleaned up. A batch's
    frame range (``render_parts``): its job prints nothing until the end, so no broken pipe
    would have stopped it."""
    require_assets()
    from facecast.demo.performance import six_emotions
    from facecast.pipeline import bake_take
    from facecast.takes import Take

    batch, _ = six_emotions()
    take = tmp_path / "t.fctake"
    Take.from_frames(batch.select(slice(0, 600))).save(take)  # 10 s: 300 frames at 30 fps
    bake_take(take)
    frames = tmp_path / "frames"
    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(blender.python)}
    caller = subprocess.Popen([sys.executable, "-c", PARENT, str(take), str(frames)], env=env,
                              start_new_session=True)  # fmt: skip
    try:
        part = tmp_path / ".frames.part"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(list(part.glob("frame_*.png"))) < 2:
            assert caller.poll() is None, "the job ended before it was killed"
            time.sleep(0.05)
        jobs = blender_jobs_of(caller.pid)
        assert len(jobs) == 1 and len(list(part.glob("frame_*.png"))) < 290
        caller.kill()
        caller.wait()
        deadline = time.monotonic() + 5
        while running(jobs[0]) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not running(jobs[0])
        time.sleep(0.5)
        assert not frames.exists()  # nothing moved into place
    finally:
        try:  # whatever of the session is left (the job, if it lived on)
            os.killpg(caller.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
