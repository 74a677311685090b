"""Issue 14, end to end as a user walks it: a Live Link Face take CSV with its timecode →
``take import`` → ``bake`` → edits → re-solve with another mapping (the edits still there) →
``blend`` (capture and edit layers separate in Blender) → ``.fbx``, ``.usd``, ``.glb``, each read
back by its own reader (Blender's FBX and glTF importers, Pixar's ``pxr``), timecode intact.

Oracles: the CSV's first Timecode cell (read here with the csv module); the core's own rig values
(``sampled_table``) and shape weights through the rig's drivers (``CharacterScene.shape_weights``,
no Blender) for what the exporters must carry; the take file's capture curves for the key counts."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from facecast.anim import edit
from facecast.anim.bake import bake
from facecast.anim.ops import sampled_table
from facecast.takes import load_take
from tests.blender.conftest import require_assets
from tests.conftest import ROOT

CSV = ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv"
NODE = shutil.which("node")
FRAMES = [5, 12, 15, 20, 25]
# one worker runs every Blender version's test, so the core's part (a module fixture) runs once
pytestmark = pytest.mark.xdist_group("phone")


def _cli(blender, *args, cwd):
    env = dict(os.environ)
    if blender is not None:
        env["FACECAST_BLENDER_PYTHON"] = str(blender.python)
    r = subprocess.run([sys.executable, "-m", "facecast", *map(str, args)], capture_output=True,
                       text=True, env=env, cwd=cwd)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return r


def _oracle_weights(take):
    """(frames, {shape: weights}) from the core alone: rig values through the drivers."""
    from facecast.character import FaceModel
    from facecast.character.scene import character_scene
    from facecast.rig import load_rig

    cols, table = sampled_table(take)
    rig = load_rig(take.curves.meta["rig"])
    sc = character_scene(FaceModel.load(), rig)
    values = np.stack([table[:, cols.index(c)] for c in rig.channels], 1)
    w = sc.shape_weights(values)
    return cols, table, {name: w[:, s] for s, name in enumerate(sc.shapes)}


def _core(*args, cwd):
    return _cli(None, *args, cwd=cwd)


@pytest.fixture(scope="module")
def phone_take(tmp_path_factory):
    """The user's walk up to the exports, in the core alone (once for every Blender version):
    import, bake, three edits on two layers, re-solve with another mapping; the glb, which the
    core writes. Returns (take, first timecode, the core's oracle)."""
    require_assets()
    tmp_path = tmp_path_factory.mktemp("phone")
    with open(CSV, newline="") as fh:
        first_timecode = list(csv.reader(fh))[1][0]
    take = tmp_path / "alex.fctake"
    _core("take", "import", CSV, "-o", take, cwd=tmp_path)
    assert load_take(take).timecode["start"] == first_timecode
    _core("bake", take, cwd=tmp_path)
    _core("edit", "key-insert", take, "--channel", "PJaw.z", "--frame", 15, "--value",
         0.2, "--falloff", 5, cwd=tmp_path)  # fmt: skip
    _core("edit", "layer-add", take, "brows", cwd=tmp_path)
    _core("edit", "key-insert", take, "--channel", "PBrows.z", "--frame", 10, "--value",
         -0.1, "--layer", "brows", cwd=tmp_path)  # fmt: skip
    _core(
        "edit",
        "key-insert",
        take,
        "--channel",
        "head.qz",
        "--frame",
        20,
        "--value",
        0.1,
        "--falloff",
        6,
        cwd=tmp_path,
    )  # a head turn, so the glb's neck has work to do
    edited = load_take(take)

    # re-solve with another mapping: the capture is the new mapping's, the edits stay on top
    r = _core("bake", take, "-m", "auto", cwd=tmp_path)
    assert "edit layers kept: edit, brows" in r.stderr
    t = load_take(take)
    assert t.curves.meta["mapping"] == "auto" and edit.layers(t) == edit.layers(edited)
    assert t.timecode["start"] == first_timecode
    fresh = bake(t, "auto", fps=t.curves.fps)  # the bare new capture, independently
    jaw = list(fresh.channels).index("PJaw.z")
    cols, table, weights = _oracle_weights(t)
    assert table[15, cols.index("PJaw.z")] == pytest.approx(
        fresh.values[15, jaw] + edit.layers(edited)[0]["keys"]["PJaw.z"][1][1], abs=1e-5
    )
    assert table[0, cols.index("PJaw.z")] == pytest.approx(fresh.values[0, jaw], abs=1e-5)

    _core("export", take, "-o", take.with_suffix(".glb"), cwd=tmp_path)
    return take, first_timecode, t, (cols, table, weights)


def test_phone_take_to_blend_fbx_usd_glb(blender, phone_take, tmp_path):
    take, first_timecode, t, (cols, table, weights) = phone_take
    glb = take.with_suffix(".glb")
    blend, fbx, usd = (tmp_path / f"alex.{x}" for x in ("blend", "fbx", "usd"))
    _cli(blender, "blend", take, "-o", blend, cwd=tmp_path)
    for out in (fbx, usd):
        _cli(blender, "export", take, "-o", out, cwd=tmp_path)
    assert not [p.name for p in tmp_path.iterdir() if ".part" in p.name]
    job = {"blend": str(blend), "fbx": str(fbx), "glb": str(glb), "frames": FRAMES}
    got = blender("blender_interchange.py", job)

    # .blend: the capture alone on its track, key for key; each layer on its own action
    b = got["blend"]
    capture = b["tracks"]["facecast capture"]
    expect_keys = {}
    for ch in t.curves.channels:
        path, index = b["targets"][ch]
        expect_keys[f"{path}[{index}]"] = len(t.curves.channel(ch)["x"])
    assert capture["keys"] == expect_keys and capture["blend"] == "REPLACE"
    jaw_path = "{}[{}]".format(*b["targets"]["PJaw.z"])
    head_path = "{}[{}]".format(*b["targets"]["head.qz"])
    assert b["edit_keys"] == {jaw_path: 3, head_path: 3} and b["edit_blend"] == "COMBINE"
    brows = b["tracks"]["facecast layer brows"]
    assert brows["keys"] == {"{}[{}]".format(*b["targets"]["PBrows.z"]): 1}
    assert brows["blend"] == "COMBINE" and not brows["mute"]
    assert b["timecode"] == first_timecode and b["timecode_fps"] == pytest.approx(60.0)
    quat = [f"head.q{c}" for c in "wxyz"]
    for f in FRAMES:  # Blender's NLA evaluates to the core's capture + layers
        got_f = b["values"][str(f)]
        for ch, v in got_f.items():
            if ch not in quat:
                assert v == pytest.approx(table[f, cols.index(ch)], abs=2e-4), (f, ch)
        # the head: the same rotation (Blender keeps the quaternion at unit length)
        q = np.array([table[f, cols.index(c)] for c in quat])
        np.testing.assert_allclose([got_f[c] for c in quat], q / np.linalg.norm(q), atol=2e-4)

    # FBX, re-imported by Blender: the shape keys' values are the drivers' at every frame tried
    x = got["fbx"]
    assert x["armatures"] and x["timecode"]["facecast_body"] == first_timecode
    for f in FRAMES:
        for name, w in weights.items():
            assert x["shapes"][str(f)][name] == pytest.approx(w[f], abs=2e-3), (f, name)

    # USD, read by pxr: UsdSkel blend-shape animation at each time code, and the stage's clock
    from pxr import Usd, UsdSkel

    stage = Usd.Stage.Open(str(usd))
    assert stage.GetTimeCodesPerSecond() == pytest.approx(t.curves.fps)
    assert stage.GetStartTimeCode() == 0 and stage.GetEndTimeCode() == len(table) - 1
    [anim] = [UsdSkel.Animation(p) for p in stage.Traverse() if p.IsA(UsdSkel.Animation)]
    names = list(anim.GetBlendShapesAttr().Get())
    for f in FRAMES:
        w = np.asarray(anim.GetBlendShapeWeightsAttr().Get(f))
        for name, expect in weights.items():
            assert w[names.index(name.replace("-", "_"))] == pytest.approx(expect[f], abs=2e-3)
    stamped = {
        p.GetName(): p.GetAttribute("userProperties:facecast_timecode").Get(0)  # sampled at 0 too
        for p in stage.Traverse()
        if p.GetAttribute("userProperties:facecast_timecode")
    }
    assert stamped == {"facecast_body": first_timecode, "facecast_rig": first_timecode}

    # glb: the validator, then Blender's glTF importer (shapes, the head turn, the eyes on the neck)
    raw = glb.read_bytes()
    js = json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])
    assert js["scenes"][0]["extras"]["facecast"]["timecode"] == first_timecode
    if NODE and (ROOT / "tools/node/node_modules/gltf-validator").exists():
        rep = subprocess.run([NODE, str(ROOT / "tools/node/validate_gltf.mjs"), str(glb)],
                             capture_output=True, text=True)  # fmt: skip
        issues = json.loads(rep.stdout)["issues"]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0
    g = got["glb"]
    assert g["timecode"] == first_timecode and g["eyes_parent"] == ["neck", "neck"]
    for f in FRAMES:
        for name, w in weights.items():
            assert g["shapes"][str(f)][name] == pytest.approx(w[f], abs=2e-3), (f, name)
        q = np.array([table[f, cols.index(f"head.q{c}")] for c in "wxyz"])
        q /= np.linalg.norm(q)
        angle = 2 * np.arccos(min(1.0, abs(q[0])))
        assert g["neck_angle"][str(f)] == pytest.approx(angle, abs=1e-3), f
    assert g["neck_angle"]["20"] > 0.15  # the head edit turned it
