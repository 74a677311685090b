"""Exports of a baked take: .glb (Khronos validator), Live Link Face CSV, BVH, JSON."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from facecast.anim.bake import bake
from facecast.anim.store import curves_from_baked, set_from_curves
from facecast.channels import conversion_matrix
from facecast.demo.performance import six_emotions
from facecast.export import export_take
from facecast.sources import read_frames
from facecast.takes import Take
from tests.conftest import ROOT

NODE = shutil.which("node")
VALIDATOR = ROOT / "tools" / "node" / "node_modules" / "gltf-validator"


@pytest.fixture(scope="module")
def take():
    batch, _ = six_emotions()
    t = Take.from_frames(batch.select(slice(0, 240)))
    b = bake(t)
    return t.with_curves(set_from_curves(curves_from_baked(b), b.fps, {"rig": "mhx-panel"}))


@pytest.mark.skipif(
    NODE is None or not VALIDATOR.exists(), reason="gltf-validator not installed (make node-tools)"
)
def test_glb_passes_the_khronos_validator(tmp_path, take):
    from facecast.character.assets import AssetsMissing

    try:
        path = export_take(take, tmp_path / "t.glb")
    except AssetsMissing as e:
        pytest.skip(str(e))
    raw = path.read_bytes()
    assert raw[:4] == b"glTF" and int.from_bytes(raw[8:12], "little") == len(raw)
    r = subprocess.run(
        [NODE, str(ROOT / "tools/node/validate_gltf.mjs"), str(path)],
        capture_output=True,
        text=True,
    )
    report = json.loads(r.stdout)
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]
    info = report["info"]
    assert info["animationCount"] == 1 and info["hasMorphTargets"]
    js = json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])
    names = js["meshes"][0]["extras"]["targetNames"]
    assert "jawOpen" in names and "mouth-retraction" in names
    assert [n["name"] for n in js["nodes"]] == ["face", "head", "eye_L", "eye_R"]


def test_live_link_face_csv_round_trip(tmp_path, take):
    path = export_take(take, tmp_path / "t.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:2] == ["Timecode", "BlendshapeCount"] and header.index(
        "JawRight"
    ) < header.index("JawLeft")
    back = read_frames(path)
    assert back.schema.id == "livelinkface61" and len(back) == len(take)
    expect = take.frames.weights @ conversion_matrix("arkit52", "livelinkface61")
    np.testing.assert_allclose(back.weights[:, :52], expect[:, :52], atol=1e-6)
    np.testing.assert_allclose(back.time, take.frames.time, atol=2e-5)
    np.testing.assert_allclose(back.head_rotation, take.frames.head_rotation, atol=1e-6)


def test_bvh_and_json(tmp_path, take):
    bvh = export_take(take, tmp_path / "t.bvh").read_text().splitlines()
    assert bvh[0] == "HIERARCHY" and "ROOT head" in bvh and "  JOINT jaw" in bvh
    frames = int(next(line for line in bvh if line.startswith("Frames:")).split()[1])
    motion = bvh[bvh.index(next(line for line in bvh if line.startswith("Frame Time"))) + 1 :]
    assert frames == len(motion) == len(take.curves.channel("PJaw.z")["x"])
    assert all(len(m.split()) == 12 for m in motion)
    data = json.loads(export_take(take, tmp_path / "t.json").read_text())
    assert data["format"] == "facecast.take-json" and "PJaw.z" in data["curves"]["channels"]


def test_export_errors(tmp_path, take):
    raw_only = take.save(tmp_path / "t.fctake")
    Take.from_frames(take.frames).save(tmp_path / "raw.fctake")
    for args, expect in (
        ([raw_only, "-o", tmp_path / "x.fbx"], "unknown export format '.fbx'"),
        ([tmp_path / "raw.fctake", "-o", tmp_path / "x.bvh"], "no curves yet"),
        ([raw_only, "-o", tmp_path / "x.csv", "--raw", "--sampled"], "not both"),
    ):
        r = subprocess.run(
            [sys.executable, "-m", "facecast", "export", *map(str, args)],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 1 and expect in r.stderr
    assert not (tmp_path / "x.bvh").exists()
