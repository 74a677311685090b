"""``facecast blend`` and ``facecast render`` through the bpy wheels (4.5 and 5.0)."""

import json
import subprocess

import numpy as np
import pytest

from facecast.anim.ops import bake_take
from facecast.demo.performance import six_emotions
from facecast.takes import Take
from tests.blender.conftest import require_assets, run_code


@pytest.fixture(scope="module")
def short_take(tmp_path_factory):
    require_assets()
    path = tmp_path_factory.mktemp("cli") / "short.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch).save(path)
    bake_take(path, 30.0, "paper")
    return path


def _cli(blender, *args):
    import os
    import sys

    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(blender.python)}
    return subprocess.run(
        [sys.executable, "-m", "facecast", *args], capture_output=True, text=True, env=env
    )


def test_blend_writes_a_scene_that_reopens_with_the_take(blender, short_take, tmp_path):
    out = tmp_path / "scene.blend"
    proc = _cli(blender, "blend", str(short_take), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 100_000 and not list(tmp_path.glob(".*part*"))
    check = (
        f"import bpy, json; bpy.ops.wm.open_mainfile(filepath={str(out)!r}); "
        "arm = [o for o in bpy.data.objects if o.get('facecast') == 'face-board'][0]; "
        "t = arm.animation_data.nla_tracks['facecast capture']; "
        "print(json.dumps({'strips': len(t.strips), 'end': bpy.context.scene.frame_end, "
        "'fps': bpy.context.scene.render.fps}))"
    )
    info = run_code(blender.python, check)
    assert info["strips"] == 1 and info["fps"] == 30 and info["end"] > 60


def test_render_writes_an_mp4(blender, short_take, tmp_path):
    out = tmp_path / "take.mp4"
    proc = _cli(blender, "render", str(short_take), "-o", str(out), "--size", "96x72")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    assert "frames/s" in proc.stderr
    # beside the performer's video (here: the first render): twice as wide, same height
    side = tmp_path / "side.mp4"
    proc = _cli(blender, "render", str(short_take), "-o", str(side), "--size", "96x72",
                "--side-video", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert _size(blender, side) == [192, 72] and _size(blender, out) == [96, 72]


def _size(blender, video):
    """Frame size of a video, read by imageio-ffmpeg in the Blender environment."""
    code = (
        "import imageio_ffmpeg, json, sys; r = imageio_ffmpeg.read_frames(sys.argv[1]); "
        "print(json.dumps(next(r)['size'])); r.close()"
    )
    res = subprocess.run(
        [str(blender.python), "-c", code, str(video)], capture_output=True, text=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["render", "{take}", "-o", "{tmp}/x.avi"], "must end in .mp4"),
        (["render", "{take}", "-o", "{tmp}/x.mp4", "--size", "big"], "--size must be"),
        (["render", "{take}", "-o", "{tmp}/x.mp4", "--engine", "povray"], "--engine must be"),
        (["blend", "{tmp}/missing.fctake", "-o", "{tmp}/x.blend"], "no such take"),
        (["blend", "{raw}", "-o", "{tmp}/x.blend"], "no curves yet"),
        (["blend", "{take}", "-o", "{tmp}/nowhere/x.blend"], "output folder does not exist"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(blender, short_take, tmp_path, args, message):
    raw = tmp_path / "raw.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch).save(raw)
    fill = {"take": str(short_take), "tmp": str(tmp_path), "raw": str(raw)}
    proc = _cli(blender, *[a.format(**fill) for a in args])
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["raw.fctake"]


def test_the_scene_has_painted_skin_brows_and_eyes(blender, short_take, tmp_path):
    """The .blend carries the core's colours (skin, brows, lips; iris and pupil) as colour
    attributes that Workbench shows, and materials that render them in EEVEE and Cycles."""
    from facecast.character import FaceModel
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    out = tmp_path / "look.blend"
    assert _cli(blender, "blend", str(short_take), "-o", str(out)).returncode == 0
    code = (
        "import bpy, json, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[1]); out = {}\n"
        "for o in bpy.data.objects:\n"
        "    tag = o.get('facecast')\n"
        "    if o.type != 'MESH' or tag is None: continue\n"
        "    a = o.data.color_attributes.active_color\n"
        "    n = len(a.data); c = [0.0] * (4 * n); a.data.foreach_get('color', c)\n"
        "    m = o.data.materials[0]\n"
        "    link = any(l.from_node.type == 'VERTEX_COLOR' and l.to_socket.name == 'Base Color'"
        " for l in m.node_tree.links)\n"
        "    out[tag] = {'name': a.name, 'colours': c, 'linked': link}\n"
        "out['color_type'] = bpy.context.scene.display.shading.color_type\n"
        "print(json.dumps(out))"
    )
    info = run_code(blender.python, code, out)
    assert info["color_type"] == "VERTEX"
    want = character_scene(FaceModel.load(), load_rig("mhx-panel"))
    for tag, colours in [("body", want.colours), ("eye_L", want.eye_colours["L"]),
                         ("eye_R", want.eye_colours["R"])]:  # fmt: skip
        got = info[tag]
        assert got["name"] == "facecast_colour" and got["linked"], tag
        np.testing.assert_allclose(np.reshape(got["colours"], (-1, 4)), colours, atol=1e-6)
