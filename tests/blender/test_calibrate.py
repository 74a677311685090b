"""``facecast eval calibrate`` end to end: a calibration take of three channels rendered on the
shapes through the bpy wheel and re-tracked by MediaPipe. The oracle is the tracker itself on
the channels every face tracker reads (an open jaw, a closed eyelid); the files are checked
against the report."""

import json
import os
import subprocess
import sys

import pytest

from facecast.takes import load_take
from tests.blender.conftest import VERSIONS, require_assets


def test_calibrate_reads_the_channels_a_tracker_sees(tmp_path):
    require_assets()
    python = VERSIONS["4.5"]
    if not python.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env)")
    pytest.importorskip("mediapipe", reason="needs facecast[mediapipe] (make installs it)")
    out = tmp_path / "cal"
    proc = subprocess.run(
        [sys.executable, "-m", "facecast", "eval", "calibrate", str(out), "--channels",
         "jawOpen,eyeBlinkLeft,eyeBlinkRight", "--samples", "1", "--json"],
        capture_output=True, text=True, env={**os.environ, "FACECAST_BLENDER_PYTHON": str(python)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["detected"] == 1.0 and d["mapping"] is None
    assert list(d["channels"]) == ["jawOpen", "eyeBlinkLeft", "eyeBlinkRight"]
    for name in ("jawOpen", "eyeBlinkLeft", "eyeBlinkRight"):
        c = d["channels"][name]
        assert c["verdict"] == "seen" and c["r"] >= 0.8 and c["response"] >= 0.3, (name, c)
    # a closed left eye is read as the left blink (ARKit's names are the face's own sides)
    left = d["channels"]["eyeBlinkLeft"]
    assert "eyeBlinkRight" not in left["also"] or left["also"]["eyeBlinkRight"] < left["response"]
    # what it wrote: the take (3 pulses of 1.3 s and 0.4 s rest, at 10 fps), the video, the report
    take = load_take(out / "calibration.fctake")
    assert len(take.frames) == round((0.4 + 3 * 1.5) * 10) + 1
    assert [c[0] for c in take.meta["calibration"]] == list(d["channels"])
    assert json.loads((out / "calibration.json").read_text()) == d
    assert (out / "calibration.mp4").stat().st_size > 0
    assert sorted(p.name for p in out.iterdir()) == [
        "calibration.fctake", "calibration.json", "calibration.mp4"
    ]  # fmt: skip
