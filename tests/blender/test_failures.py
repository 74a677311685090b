"""Issue 16 item 5 in the extension: a user's error is one report and a cancelled operator; a
bug is not swallowed (Blender raises it with the traceback); a search of a mistyped library path
creates nothing; a bug in a headless job shows its traceback to the caller."""

import json
import subprocess

import pytest

from facecast.blenderjob import run_job
from facecast.errors import FacecastError
from tests.blender.conftest import require_assets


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
