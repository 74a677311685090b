"""``facecast blend`` and ``facecast render`` through the bpy wheels (4.2, 4.5 and 5.0)."""

import json
import subprocess

import numpy as np
import pytest

from facecast.anim.ops import sampled_table
from facecast.demo.performance import six_emotions
from facecast.errors import FacecastError
from facecast.pipeline import bake_take
from facecast.takes import Take, load_take
from tests.blender.conftest import require_assets, run_code


@pytest.fixture(scope="module")
def short_take(tmp_path_factory):
    require_assets()
    path = tmp_path_factory.mktemp("cli") / "short.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch).save(path)
    bake_take(path, 30.0, "paper")
    return path


@pytest.fixture(scope="module")
def tiny_take(tmp_path_factory):
    """21 frames at 30 fps (a render costs about 0.2 s a frame whatever its size): for the tests
    of what a render writes, not of how the face looks."""
    require_assets()
    path = tmp_path_factory.mktemp("cli") / "tiny.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch.select(slice(0, 41))).save(path)
    bake_take(path, 30.0, "paper")
    return path


def _cli(blender, *args):
    import os
    import sys

    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(blender.python)}
    return subprocess.run(
        [sys.executable, "-m", "facecast", *args], capture_output=True, text=True, env=env
    )


def _blend(blender, take, out, *args):
    """``facecast blend`` into ``out``; the scene must be written."""
    proc = _cli(blender, "blend", str(take), "-o", str(out), *args)
    assert proc.returncode == 0, proc.stderr
    return out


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


def test_render_take_writes_the_blend_in_the_same_run(blender, tiny_take, tmp_path, monkeypatch):
    """The demo's Blender step: facecast.app.render_take with ``blend`` renders the video and
    saves the scene in one Blender run."""
    from facecast.app import render_take

    monkeypatch.setenv("FACECAST_BLENDER_PYTHON", str(blender.python))
    r = render_take(tiny_take, tmp_path / "t.mp4", size=(96, 72), blend=tmp_path / "t.blend",
                    samples=1)  # fmt: skip
    assert (tmp_path / "t.mp4").read_bytes()[4:8] == b"ftyp"
    blend = tmp_path / "t.blend"
    assert blend.stat().st_size > 100_000 and r["blend"] == str(blend)
    # every frame of the take's curves, as the core samples them
    assert r["frames"] == len(sampled_table(load_take(tiny_take))[1])


def test_render_writes_an_mp4(blender, tiny_take, tmp_path):
    """(With FXAA, ``--samples 1``: this test is about what a render writes, not its look.)"""
    out = tmp_path / "take.mp4"
    proc = _cli(blender, "render", str(tiny_take), "-o", str(out), "--size", "96x72",
                "--samples", "1")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    assert "frames/s" in proc.stderr
    # beside the performer's video (here: the first render): twice as wide, same height
    side = tmp_path / "side.mp4"
    proc = _cli(blender, "render", str(tiny_take), "-o", str(side), "--size", "96x72",
                "--samples", "1", "--side-video", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert _size(blender, side) == [192, 72] and _size(blender, out) == [96, 72]


def test_blenders_own_ffmpeg_writes_the_mp4(blender, tiny_take, tmp_path, monkeypatch):
    """``encoder: blender`` (what the extension zip, which carries no ffmpeg binary, uses): the
    MP4 written by Blender's FFmpeg holds every frame, each close to the same frame rendered as
    PNG (oracle: the PNG sequence, decoded by Pillow; the MP4 by imageio-ffmpeg)."""
    from PIL import Image

    from facecast.blenderjob import run_job

    monkeypatch.setenv("FACECAST_BLENDER_PYTHON", str(blender.python))
    job = {"take": str(tiny_take), "size": [96, 72], "samples": 1}
    seen = []
    video = tmp_path / "own.mp4"
    r = run_job({**job, "render": str(video), "encoder": "blender"},
                progress=lambda done, total: seen.append(done))  # fmt: skip
    assert r["video"] == str(video) and video.read_bytes()[4:8] == b"ftyp"
    assert seen == list(range(1, r["frames"] + 1)) and not list(tmp_path.glob(".*part*"))
    run_job({**job, "frames_dir": str(tmp_path / "png")})
    frames = tmp_path / "frames.npy"
    run_code(
        blender.python,
        "import imageio_ffmpeg, json, sys, numpy as np; "
        "r = imageio_ffmpeg.read_frames(sys.argv[1]); m = next(r); w, h = m['size']; "
        "a = np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in r]); "
        "np.save(sys.argv[2], a); print(json.dumps({}))",
        video,
        frames,
    )
    got = np.load(frames).astype(float)
    pngs = sorted((tmp_path / "png").iterdir())
    assert got.shape == (len(pngs), 72, 96, 3) and len(pngs) == r["frames"]
    for i in (0, len(pngs) // 2, len(pngs) - 1):
        want = np.asarray(Image.open(pngs[i]).convert("RGB"), float)
        assert np.abs(got[i] - want).mean() < 4.0, i  # lossy H.264 at CRF 20, 0–255
    # asked for where it cannot: one line, nothing written
    with pytest.raises(FacecastError, match="cannot put a video beside"):
        run_job({**job, "render": str(tmp_path / "side.mp4"), "encoder": "blender",
                 "side_video": str(video)})  # fmt: skip
    assert not (tmp_path / "side.mp4").exists()


STOPPED = r"""
import json, os, sys, tempfile
from pathlib import Path
import bpy
from facecast.errors import FacecastError
from facecast_blender import render
out, encoder = Path(sys.argv[1]), sys.argv[2]
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 3
job = render.VideoRender(scene, str(out), size=(64, 48), samples=1, encoder=encoder)
job.start()
rendered = job.done
job.total += 1  # as if Esc had stopped the job before its last frame
try:
    job.finish()
    said = None
except FacecastError as e:
    said = str(e)
job.close()
left = sorted(p.name for p in out.parent.iterdir())
tmp = [p for p in os.listdir(tempfile.gettempdir()) if p.startswith("facecast-render-")]
print(json.dumps({"rendered": rendered, "said": said, "left": left, "tmp": tmp,
                  "filepath": scene.render.filepath, "x": scene.render.resolution_x}))
"""


@pytest.mark.parametrize("encoder", ["ffmpeg", "blender"])
def test_a_render_short_of_frames_says_so_and_leaves_nothing(
    blender, tmp_path, encoder, monkeypatch
):
    """What the panel's Esc leads to (``test_gui_jobs.py``): a render that ended short of the
    scene's frames is one line naming the video and the frames done, and leaves no video, no
    partial one and no frames (a TMPDIR of its own), with the scene's output settings back."""
    (tmp_path / "out").mkdir()
    (tmp_path / "tmp").mkdir()
    out = tmp_path / "out" / "v.mp4"
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    r = run_code(blender.python, STOPPED, out, encoder)
    assert r["rendered"] == 3
    assert r["said"] == f"{out}: the render stopped after 3 of 4 frames; nothing was written"
    assert r["left"] == [] and r["tmp"] == []
    assert r["filepath"] == "/tmp/" and r["x"] == 1920  # Blender's defaults, as before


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


BAD = [  # (arguments, what the one line says, whether Blender is reached)
    (["render", "{take}", "-o", "{tmp}/x.avi"], "must end in .mp4", False),
    (["render", "{take}", "-o", "{tmp}/x.mp4", "--size", "big"], "--size must be", False),
    (["render", "{take}", "-o", "{tmp}/x.mp4", "--engine", "povray"], "--engine must be", False),
    (["render", "{take}", "-o", "{tmp}/x.mp4", "--samples", "7"],
     "--samples for workbench must be one of 0, 1, 5, 8, 11, 16 or 32", False),
    (["render", "{take}", "-o", "{tmp}/x.mp4", "--engine", "cycles", "--samples", "0"],
     "--samples for cycles must be a count from 1", False),
    (["blend", "{tmp}/missing.fctake", "-o", "{tmp}/x.blend"], "no such take", False),
    (["blend", "{raw}", "-o", "{tmp}/x.blend"], "no curves yet", True),
    (["blend", "{take}", "-o", "{tmp}/nowhere/x.blend"], "output folder does not exist", True),
]  # fmt: skip


def _bad_input(python, take, tmp_path, args, message):
    import os
    import sys

    raw = tmp_path / "raw.fctake"
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    Take.from_frames(batch).save(raw)
    fill = {"take": str(take), "tmp": str(tmp_path), "raw": str(raw)}
    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(python)}
    proc = subprocess.run([sys.executable, "-m", "facecast", *[a.format(**fill) for a in args]],
                          capture_output=True, text=True, env=env)  # fmt: skip
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["raw.fctake"]


@pytest.mark.parametrize(("args", "message"), [b[:2] for b in BAD if b[2]])
def test_bad_input_is_one_line_and_writes_nothing(blender, short_take, tmp_path, args, message):
    """What the Blender job itself refuses, under every version."""
    _bad_input(blender.python, short_take, tmp_path, args, message)


@pytest.mark.parametrize(("args", "message"), [b[:2] for b in BAD if not b[2]])
def test_bad_arguments_are_one_line_before_blender_starts(short_take, tmp_path, args, message):
    """What the command line refuses before any Blender runs (once: no version is involved;
    the Blender named does not exist, so reaching it would fail differently)."""
    _bad_input(tmp_path / "no-blender" / "python", short_take, tmp_path, args, message)


def test_the_scene_has_painted_skin_brows_and_eyes(blender, short_take, tmp_path):
    """The .blend carries the core's colours (skin, brows, lips; iris and pupil) as colour
    attributes that Workbench shows, and materials that render them in EEVEE and Cycles (the
    body's from its lit colours, the inside of the mouth lighter)."""
    from facecast.character import FaceModel
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    out = _blend(blender, short_take, tmp_path / "look.blend")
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
        "    bsdf = next(n for n in m.node_tree.nodes if n.type == 'BSDF_PRINCIPLED')\n"
        "    surface = {s.name: s.default_value for s in bsdf.inputs"
        " if s.name in ('Roughness', 'Coat Weight', 'Coat Roughness', 'IOR')}\n"
        "    read = next(n for n in m.node_tree.nodes if n.type == 'VERTEX_COLOR').layer_name\n"
        "    rc = [0.0] * (4 * n)\n"
        "    o.data.color_attributes[read].data.foreach_get('color', rc)\n"
        "    out[tag] = {'name': a.name, 'colours': c, 'linked': link, 'surface': surface,"
        " 'read': read, 'read_colours': rc}\n"
        "out['color_type'] = bpy.context.scene.display.shading.color_type\n"
        "print(json.dumps(out))"
    )
    info = run_code(blender.python, code, out)
    assert info["color_type"] == "VERTEX"
    want = character_scene(FaceModel.load(), load_rig("mhx-panel"))
    lit = {"body": want.lit_colours}
    for tag, colours in [("body", want.colours), ("eye_L", want.eye_colours["L"]),
                         ("eye_R", want.eye_colours["R"])]:  # fmt: skip
        got = info[tag]
        assert got["name"] == "facecast_colour" and got["linked"], tag
        assert got["read"] == ("facecast_lit_colour" if tag in lit else "facecast_colour"), tag
        np.testing.assert_allclose(np.reshape(got["read_colours"], (-1, 4)),
                                   lit.get(tag, colours), atol=1e-6)  # fmt: skip
        # MPFB2's surface settings (the CC0 enhanced skin and procedural eye), read here
        from facecast.character.look import mpfb_materials

        want_surface = mpfb_materials()["skin" if tag == "body" else "eye"]
        for socket, value in want_surface.items():
            assert got["surface"][socket] == pytest.approx(value, abs=1e-6), (tag, socket)
        np.testing.assert_allclose(np.reshape(got["colours"], (-1, 4)), colours, atol=1e-6)


def _edge_energy(png) -> float:
    """Mean absolute difference of neighbouring pixels' brightness: aliased edges raise it."""
    from PIL import Image

    g = np.asarray(Image.open(png).convert("L"), float)
    return float(np.abs(np.diff(g, axis=0)).mean() + np.abs(np.diff(g, axis=1)).mean())


def test_render_writes_a_png_sequence_with_progress(blender, tiny_take, tmp_path):
    """A folder as output: one PNG per frame, replaced as a whole on a second render; the job
    reports each frame as it goes (the CLI's progress bar and time left). The second render has
    no anti-aliasing (samples 0): its edges are harder than the first's (the default 5)."""
    from facecast.blenderjob import run_job
    from facecast.takes import load_take

    frames = tmp_path / "frames"
    proc = _cli(blender, "render", str(tiny_take), "-o", str(frames), "--size", "64x48")
    assert proc.returncode == 0, proc.stderr
    curves = load_take(tiny_take).curves
    last = int(curves.x.max())
    names = sorted(p.name for p in frames.iterdir())
    assert names == [f"frame_{i:06d}.png" for i in range(last + 1)]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in frames.iterdir())
    assert not list(tmp_path.glob(".*part*"))
    smooth = [_edge_energy(frames / f"frame_{i:06d}.png") for i in (0, last)]
    seen = []
    import os

    os.environ["FACECAST_BLENDER_PYTHON"] = str(blender.python)
    try:
        r = run_job({"take": str(tiny_take), "frames_dir": str(frames), "size": [64, 48],
                     "samples": 0},
                    progress=lambda done, total: seen.append((done, total)))  # fmt: skip
    finally:
        del os.environ["FACECAST_BLENDER_PYTHON"]
    assert r["frames_dir"] == str(frames)
    assert seen == [(i, last + 1) for i in range(1, last + 2)]
    assert len(list(frames.iterdir())) == last + 1
    hard = [_edge_energy(frames / f"frame_{i:06d}.png") for i in (0, last)]
    assert all(h > 1.05 * s for h, s in zip(hard, smooth, strict=True)), (hard, smooth)
    # a folder that holds anything else is not replaced
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    proc = _cli(blender, "render", str(tiny_take), "-o", str(other), "--size", "32x24")
    assert proc.returncode == 1 and "not an earlier frame sequence" in proc.stderr
    assert [p.name for p in other.iterdir()] == ["notes.txt"]


def test_portrait_camera_and_three_lights(blender, short_take, tmp_path):
    """The camera frames the head (crown near the top edge, the eyes a little above the middle)
    and the scene has key, fill and rim lights, the mouth light, a neutral grey background,
    and Workbench's screen-space cavity drawing the creases darker (the judge's setting), in
    the render and in every 3D viewport of the file, each looking through the camera."""
    out = _blend(blender, short_take, tmp_path / "frame.blend")
    code = (
        "import bpy, json, sys\n"
        "from bpy_extras.object_utils import world_to_camera_view as w2c\n"
        "from mathutils import Vector\n"
        "bpy.ops.wm.open_mainfile(filepath=sys.argv[1], load_ui=True); sc = bpy.context.scene\n"
        "sh = sc.display.shading; ob = {o.get('facecast'): o for o in bpy.data.objects}\n"
        "views = sorted({(v.shading.color_type, v.shading.show_cavity, v.shading.cavity_type,"
        " v.shading.curvature_ridge_factor, v.shading.curvature_valley_factor,"
        " v.region_3d.view_perspective)"
        " for s in bpy.data.screens for a in s.areas for v in a.spaces if v.type == 'VIEW_3D'})\n"
        "body = ob['body']; top = max((body.matrix_world @ v.co for v in body.data.vertices),"
        " key=lambda p: p.z)\n"
        "eye = [o.matrix_world @ (sum((Vector(b) for b in o.bound_box), Vector()) / 8)"
        " for k, o in ob.items() if str(k).startswith('eye_')]\n"
        "lights = sorted(o.name for o in bpy.data.objects if o.type == 'LIGHT')\n"
        "print(json.dumps({'top': w2c(sc, sc.camera, top)[1],"
        " 'eyes': [w2c(sc, sc.camera, e)[:2] for e in eye], 'lights': lights,"
        " 'kinds': sorted({o.data.type for o in bpy.data.objects if o.type == 'LIGHT'}),"
        " 'world': list(sc.world.color), 'cavity': [sh.show_cavity, sh.cavity_type,"
        " sh.curvature_ridge_factor, sh.curvature_valley_factor], 'views': views}))"
    )
    info = run_code(blender.python, code, out)
    assert info["cavity"] == [True, "SCREEN", 0.0, 1.5]
    # the animator's viewports (the file's own screens) show the same in Solid mode, where
    # Blender's default is one flat material colour and no cavity, and look through the portrait
    # camera (Blender's default: a perspective view of the whole figure from afar)
    assert info["views"] == [["VERTEX", True, "SCREEN", 0.0, 1.5, "CAMERA"]]
    assert 0.9 <= info["top"] <= 1.0  # the crown just inside the top edge
    for x, y in info["eyes"]:
        assert 0.3 < x < 0.7 and 0.5 < y < 0.7
    assert info["lights"] == ["facecast_fill", "facecast_key", "facecast_mouth", "facecast_rim"]
    assert info["kinds"] == ["AREA", "POINT"]
    assert max(info["world"]) - min(info["world"]) < 1e-6 and 0.1 < info["world"][0] < 0.3


def test_framing_a_scene_without_a_character_adds_no_mouth_light(blender):
    """``frame_face`` on an empty scene (a render before the character is built): the camera and
    the key, fill and rim lights, no mouth light, and no error."""
    from tests.conftest import ROOT

    code = (
        "import bpy, json, sys\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "from facecast_blender import render\n"
        "for o in list(bpy.data.objects): bpy.data.objects.remove(o)\n"
        "render.frame_face(bpy.context.scene)\n"
        "print(json.dumps({'lights': sorted(o.name for o in bpy.data.objects"
        " if o.type == 'LIGHT'), 'camera': bpy.context.scene.camera is not None}))"
    )
    info = run_code(blender.python, code, ROOT / "blender")
    assert info == {"lights": ["facecast_fill", "facecast_key", "facecast_rim"], "camera": True}


def test_the_mouth_light_lights_the_open_mouth_only_and_turns_with_the_head(
    blender, short_take, tmp_path
):
    """Cycles at the take's widest jaw opening, with the mouth light and without it: the pixels
    it changes (over 5 × 5 pixel means: path-tracing noise moves single pixels everywhere) all
    lie inside the outline of the lips and the inside of the mouth on the image, enough of them
    to show, and the opening gets lighter (before it, an open mouth rendered nearly black); with
    the head bone turned 30° the light stays at the same place among the teeth."""
    import numpy as np
    from PIL import Image
    from scipy.ndimage import uniform_filter

    from facecast.character import FaceModel
    from facecast.character.look import mpfb_regions
    from facecast.character.teeth import build_teeth

    a = FaceModel.load().assets
    regions = mpfb_regions()
    inside = np.concatenate([regions["lips"], regions["inside_mouth"]])
    mouth = np.flatnonzero(np.isin(a.body, inside))
    # the crowns come last in the body mesh, after the lashes and the tongue
    crowns = len(build_teeth(a.vertices, a.faces, a.parts["teeth"]).vertices)
    teeth = len(a.body) + len(a.parts["lashes"]) + len(a.parts["tongue"]) + np.arange(crowns)
    out = _blend(blender, short_take, tmp_path / "mouth.blend")
    code = (
        "import bpy, json, sys\n"
        "import numpy as np\n"
        "from bpy_extras.object_utils import world_to_camera_view as w2c\n"
        "from mathutils import Euler\n"
        "bpy.ops.wm.open_mainfile(filepath=sys.argv[1]); sc = bpy.context.scene\n"
        "mouth, teeth = json.loads(sys.argv[2]), json.loads(sys.argv[3])\n"
        "ob = {o.get('facecast'): o for o in bpy.data.objects}\n"
        "body, light = ob['body'], ob['light:facecast_mouth']\n"
        "kb = body.data.shape_keys.key_blocks['jawOpen']\n"
        "best = max(range(sc.frame_start, sc.frame_end + 1),"
        " key=lambda f: (sc.frame_set(f), kb.value)[1])\n"
        "sc.frame_set(best)\n"
        "def world():\n"
        "    dg = bpy.context.evaluated_depsgraph_get(); ev = body.evaluated_get(dg)\n"
        "    return [ev.matrix_world @ v.co for v in ev.data.vertices]\n"
        "co = world()\n"
        "uv = np.array([list(w2c(sc, sc.camera, co[i])[:2]) for i in mouth])\n"
        "rel = lambda co: list(light.matrix_world.translation - sum((co[i] for i in teeth),"
        " co[0] * 0) / len(teeth))\n"
        "before = rel(co)\n"
        "sc.render.engine = 'CYCLES'; sc.cycles.samples = 16; sc.cycles.device = 'CPU'\n"
        "sc.render.resolution_x, sc.render.resolution_y = 320, 240\n"
        "sc.render.resolution_percentage = 100\n"
        "for name, energy in (('on', light.data.energy), ('off', 0.0)):\n"
        "    light.data.energy = energy\n"
        "    sc.render.filepath = sys.argv[4] + name + '.png'\n"
        "    bpy.ops.render.render(write_still=True)\n"
        "head = body.parent.pose.bones[body['facecast_head_bone']]\n"
        "head.rotation_mode = 'XYZ'; head.rotation_euler = Euler((0.0, 0.0, 0.5236))\n"
        "bpy.context.view_layer.update()\n"
        "print(json.dumps({'frame': best, 'jaw': kb.value, 'uv': uv.tolist(),"
        " 'before': before, 'turned': rel(world())}))"
    )
    info = run_code(blender.python, code, out, json.dumps(mouth.tolist()),
                    json.dumps(teeth.tolist()), str(tmp_path / "mouth_"))  # fmt: skip
    assert info["jaw"] > 0.3
    on, off = (np.asarray(Image.open(tmp_path / f"mouth_{k}.png").convert("RGB"), float) / 255
               for k in ("on", "off"))  # fmt: skip
    h, w = on.shape[:2]
    uv = np.asarray(info["uv"])
    m = 4  # pixels: the 5 × 5 mean's reach and the lips' anti-aliased edge
    x0, x1 = uv[:, 0].min() * w - m, uv[:, 0].max() * w + m
    y0, y1 = (1 - uv[:, 1].max()) * h - m, (1 - uv[:, 1].min()) * h + m
    changed = np.abs(uniform_filter(on, (5, 5, 1)) - uniform_filter(off, (5, 5, 1))).max(axis=2)
    changed = changed > 0.03
    ys, xs = np.nonzero(changed)
    assert len(xs) >= 20, "the mouth light shows nowhere"
    assert ((xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)).all(), "it lights outside the mouth"
    hole = off.max(axis=2) < 0.1  # what rendered nearly black without it: the opening
    assert hole.sum() >= 20
    assert on[hole].mean() > off[hole].mean() + 0.05
    # head-turned: the light keeps its place among the teeth (parented to the head bone)
    np.testing.assert_allclose(np.linalg.norm(info["turned"]), np.linalg.norm(info["before"]),
                               atol=2e-3)  # fmt: skip


def test_gaze_target_mode_aims_both_eyes_at_the_gaze_bone(blender, short_take, tmp_path):
    """--gaze target: a Gaze bone in front of the face, both eyes aim at it (their view axis
    passes through it), and they look where the rotation mode turns them (within the vergence
    of a target 0.6 m away)."""
    target = _blend(blender, short_take, tmp_path / "target.blend", "--gaze", "target")
    rotation = _blend(blender, short_take, tmp_path / "rotation.blend", "--gaze", "rotation")
    code = (
        "import bpy, json, sys\n"
        "bpy.ops.wm.open_mainfile(filepath=sys.argv[1]); sc = bpy.context.scene\n"
        "arm = [o for o in bpy.data.objects if o.get('facecast') == 'face-board'][0]\n"
        "out = {'gaze_bone': 'Gaze' in arm.data.bones, 'frames': []}\n"
        "for f in range(sc.frame_start, sc.frame_end + 1, 7):\n"
        "    sc.frame_set(f); row = {}\n"
        "    for b in ('Eye_L', 'Eye_R'):\n"
        "        m = arm.matrix_world @ arm.pose.bones[b].matrix\n"
        "        row[b] = [list(m.translation), list(-m.col[1].xyz.normalized())]\n"
        "    if out['gaze_bone']:\n"
        "        row['Gaze'] = list(arm.matrix_world @ arm.pose.bones['Gaze'].head)\n"
        "    out['frames'].append(row)\n"
        "print(json.dumps(out))"
    )
    t, r = run_code(blender.python, code, target), run_code(blender.python, code, rotation)
    assert t["gaze_bone"] and not r["gaze_bone"]
    spread = []
    for ft, fr in zip(t["frames"], r["frames"], strict=True):
        gaze = np.array(ft["Gaze"])
        for b in ("Eye_L", "Eye_R"):
            pos, view = (np.array(v) for v in ft[b])
            to = (gaze - pos) / np.linalg.norm(gaze - pos)
            assert np.degrees(np.arccos(np.clip(to @ view, -1, 1))) < 0.5  # aims at the bone
            other = np.array(fr[b][1])
            spread.append(np.degrees(np.arccos(np.clip(view @ other, -1, 1))))
    assert max(spread) < 4.0  # the same look, up to the eyes' convergence on the target
    # the rotation mode's eyes really move (the test would pass on a frozen gaze otherwise)
    views = np.array([f["Eye_L"][1] for f in r["frames"]])
    assert np.degrees(np.arccos(np.clip(views @ views[0], -1, 1))).max() > 3.0
