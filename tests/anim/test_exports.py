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
from facecast.formats import export_take, read_frames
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


def _validate(path):
    r = subprocess.run(
        [NODE, str(ROOT / "tools/node/validate_gltf.mjs"), str(path)],
        capture_output=True,
        text=True,
    )
    return json.loads(r.stdout)


def _json_chunk(raw: bytes) -> dict:
    return json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])


@pytest.mark.skipif(
    NODE is None or not VALIDATOR.exists(), reason="gltf-validator not installed (make node-tools)"
)
def test_glb_passes_the_khronos_validator(tmp_path, take):
    from facecast.channels import get_schema
    from facecast.character import FaceModel
    from facecast.character.assets import AssetsMissing
    from facecast.formats.gltf import write_glb

    try:
        model = FaceModel.load()
    except AssetsMissing as e:
        pytest.skip(str(e))
    path = export_take(take, tmp_path / "t.glb")
    raw = path.read_bytes()
    assert raw[:4] == b"glTF" and int.from_bytes(raw[8:12], "little") == len(raw)
    report = _validate(path)
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"][:5]
    info = report["info"]
    assert info["animationCount"] == 1 and info["hasMorphTargets"] and info["hasSkins"]
    assert info["materialCount"] == 2
    js = _json_chunk(raw)
    names = js["meshes"][0]["extras"]["targetNames"]
    assert names == list(model.shape_names)  # every shape the character has
    prim = js["meshes"][0]["primitives"][0]
    assert {"POSITION", "NORMAL", "COLOR_0", "JOINTS_0", "WEIGHTS_0"} <= set(prim["attributes"])
    assert [n["name"] for n in js["nodes"]] == ["face", "root", "neck", "eye_L", "eye_R"]
    assert js["nodes"][2]["children"] == [3, 4]  # the eyes turn with the head
    assert js["skins"][0]["joints"] == [1, 2] and js["nodes"][0]["skin"] == 0
    targets = {c["target"]["node"]: c["target"]["path"] for c in js["animations"][0]["channels"]}
    assert targets == {0: "weights", 2: "rotation", 3: "rotation", 4: "rotation"}
    # the full ARKit 52 under their standard names, in Apple's order
    arkit = write_glb(take, tmp_path / "a.glb", arkit52=True)
    assert _validate(arkit)["issues"]["numWarnings"] == 0
    js = _json_chunk(arkit.read_bytes())
    assert js["meshes"][0]["extras"]["targetNames"] == list(get_schema("arkit52").channels)


def test_glb_normals_are_the_faces_normals(tmp_path, take):
    """Every vertex normal is unit length and points the way of the triangles around it (the
    cross product of their edges, computed here from the file's own positions and indices)."""
    from facecast.character.assets import AssetsMissing

    try:
        path = export_take(take, tmp_path / "t.glb")
    except AssetsMissing as e:
        pytest.skip(str(e))
    raw = path.read_bytes()
    js = _json_chunk(raw)
    start = 20 + int.from_bytes(raw[12:16], "little") + 8
    prim = js["meshes"][0]["primitives"][0]

    def read(acc_index, dtype, width):
        acc = js["accessors"][acc_index]
        view = js["bufferViews"][acc["bufferView"]]
        off = start + view["byteOffset"]
        return np.frombuffer(raw[off : off + view["byteLength"]], dtype).reshape(-1, width)

    pos = read(prim["attributes"]["POSITION"], np.float32, 3)
    nor = read(prim["attributes"]["NORMAL"], np.float32, 3)
    tri = read(prim["indices"], np.uint32, 3)
    np.testing.assert_allclose(np.linalg.norm(nor, axis=1), 1.0, atol=1e-5)
    fn = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
    agree = np.einsum("ij,ij->i", fn, nor[tri[:, 0]])
    assert np.mean(agree > 0) > 0.99  # smooth normals lean with their faces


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
        ([raw_only, "-o", tmp_path / "x.abc"], "unknown export format '.abc'"),
        ([tmp_path / "raw.fctake", "-o", tmp_path / "x.fbx"], "no curves yet"),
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
