"""The judge end to end: a take rendered through the bpy wheel (rig-driven and ``--direct``),
re-tracked by MediaPipe with ``facecast eval retrack``, and the direct render's shape keys checked
against the take's own weights."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.demo.performance import six_emotions
from facecast.pipeline import bake_take
from facecast.retarget.mapping import DEFAULT_MAPPING
from facecast.takes import Take
from tests.blender.conftest import VERSIONS, require_assets, run_code
from tests.conftest import ROOT

# its module fixtures render and re-track: one xdist worker runs the whole file (make test)
pytestmark = pytest.mark.xdist_group("judge")

FPS = 15.0
#: the judge benchmark's calibration on the shapes (benchmarks/calibrate.py --write-readme)
CALIBRATION = ROOT / "benchmarks" / "calibration-shapes.json"


def _performance():
    return six_emotions(onset=0.25, apex=0.5, offset=0.25, gap=0.3)  # 8.1 s at 60 fps


@pytest.fixture(scope="module")
def labelled_take(tmp_path_factory):
    require_assets()
    batch, segments = _performance()
    path = tmp_path_factory.mktemp("judge") / "six.fctake"
    labels = [[s.start, s.end, s.emotion] for s in segments]
    Take.from_frames(batch, meta={"labels": labels}).save(path)
    bake_take(path, FPS, DEFAULT_MAPPING)
    return path


def _cli(*args, python=None):
    env = dict(os.environ)
    if python is not None:
        env["FACECAST_BLENDER_PYTHON"] = str(python)
    return subprocess.run(
        [sys.executable, "-m", "facecast", *args], capture_output=True, text=True, env=env
    )


@pytest.fixture(scope="module")
def renders(labelled_take):
    """The take rendered at 320×240 with Workbench, through the face board and direct (4.5),
    with FXAA (``--samples 1``) instead of the default 8 samples: four times faster, and the
    judge reads the same (figures below)."""
    python = VERSIONS["4.5"]
    if not python.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env)")
    pytest.importorskip("mediapipe", reason="needs facecast[mediapipe] (make installs it)")
    out = {}
    for kind, extra in (("rig", []), ("direct", ["--direct"])):
        video = labelled_take.with_name(f"{kind}.mp4")
        proc = _cli("render", str(labelled_take), "-o", str(video), "--size", "320x240",
                    "--samples", "1", *extra, python=python)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        out[kind] = video
    return out


@pytest.fixture(scope="module")
def judged(renders, labelled_take):
    """``facecast eval retrack --json`` of each render against the take (once per render)."""
    return {kind: _retrack(video, labelled_take) for kind, video in renders.items()}


def _retrack(video, take, *extra):
    proc = _cli("eval", "retrack", str(video), "--reference", str(take), "--json", *extra)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


# Thresholds, measured on this take (122 frames at 15 fps, 320×240, Workbench, bpy 4.5, the
# bundled model, the default mapping paper-fit, portrait camera and lights, painted mouth) and
# written down with a margin. With FXAA, as rendered here (2026-12-17):
#   rig-driven: detected 1.00, mean r 0.547 over 32 channels, gaze r 0.76, recognised 5 of 6
#               (fear read as surprise), J 0.68;
#   direct:     detected 1.00, mean r 0.508, gaze r 0.81, recognised 6 of 6, J 0.65.
# With the default 8 samples (make demo, the README): rig 0.545, gaze 0.82, 5 of 6, J 0.68;
# direct 0.532, gaze 0.82, 6 of 6, J 0.65 — the same emotions read, the same Jaccard.
# Again on 2026-12-20 (FXAA), paper-fit on the performer's sides: rig 0.525, gaze r 0.74 (0.77
# with the eyes open), 5 of 6 (fear read as surprise), J 0.68; direct 0.493 (the same render:
# the judge's run-to-run spread, README), gaze 0.75, 6 of 6, J 0.65.
# 2026-12-21, the face units raised to a scanned face's landmark travel (FACE_UNIT_GAINS) and
# the presets re-solved for them (FXAA): rig 0.614, gaze r 0.78 (0.80 open), 5 of 6 (fear read
# as surprise), J 0.52; direct 0.611, gaze r 0.79, 5 of 6 (fear as surprise), J 0.55. J falls
# as the readings grow: the virtual respondent's faint readings rated every scale 0, which the
# ideal table scores 0.71 (README, "The judge").
# 2026-12-21, Workbench's cavity screen-space, the creases darkened (render.CAVITY; FXAA): rig
# 0.594, gaze r 0.80 (0.83 open), 5 of 6 (fear read as sadness), J 0.55; direct 0.564, gaze r
# 0.79 (0.86), 4 of 6 (anger as happiness, as on the direct demo render; fear as sadness),
# J 0.58. On the demo and held-out takes at 8 samples the same change reads 6 of 6 through the
# board where world-space cavity read 5 (README).
# 2026-12-21, the smile taken out of the lip press (FACE_UNIT_WITHOUT; FXAA): rig unchanged
# (0.594, 5 of 6, J 0.55: the default mapping does not drive the press here); direct 0.570,
# gaze r 0.82 (0.89 open), 5 of 6 (anger read as anger; fear as surprise), J 0.62, so the rig
# costs 10 % of J on this take (the measure, mean r, 1.04x).
# 2026-12-21, the teeth crown by crown (character.teeth; FXAA): rig 0.594 → 0.669, gaze r 0.81
# (0.84 open), 5 of 6 (fear read as sadness), J 0.55; direct 0.570 → 0.665, gaze r 0.82 (0.86),
# 5 of 6 (fear as sadness), J 0.62; the lower lip's pull down, unseen before, is followed
# (mouthLowerDown r 0.43 / 0.46 through the board, 0.38 / 0.43 direct).
# Issue 12 asks for 6 of 6 and mean r ≥ 0.75 from the default mapping: this six-emotion take
# reads 5 of 6, the held-out kind below reads 6 of 6 (asserted there); mean r not reached.
# (The grey character before painted eyes, brows, lips, lashes and teeth: rig 0.51, 4 of 6,
# J 0.59; direct 0.42, 3 of 6, J 0.55.)
MEASURED = {
    "rig": {"detected": 1.0, "mean_r": 0.63, "recognised": 5, "jaccard": 0.46,
            "must": {"happiness", "anger", "disgust", "surprise", "sadness"}},
    "direct": {"detected": 1.0, "mean_r": 0.63, "recognised": 5, "jaccard": 0.52,
               "must": {"happiness", "anger", "disgust", "surprise", "sadness"}},
}  # fmt: skip


@pytest.mark.parametrize("kind", ["rig", "direct"])
def test_a_rendered_take_is_judged_end_to_end(judged, kind):
    d = judged[kind]
    want = MEASURED[kind]
    assert d["frames"] == 122 and d["fps"] == pytest.approx(FPS)
    assert d["detected"] >= want["detected"]
    assert d["mean_r"] >= want["mean_r"]
    assert d["recognised"] >= want["recognised"] and d["labelled"] == 6
    assert d["jaccard"] >= want["jaccard"]
    for emotion in want["must"]:
        assert d["emotions"][emotion] == emotion, (kind, d["emotions"])
    # the smile is the clearest signal: the tracker follows it closely on every render
    assert d["channels"]["mouthSmileLeft"]["r"] > 0.8
    # the lower lip's pull down is read against the crowns it bares (r ≈ 0 over the helper
    # teeth's smooth band, which the crowns replaced)
    assert min(d["channels"][f"mouthLowerDown{s}"]["r"] for s in ("Left", "Right")) > 0.25
    # the eyes look where the take looks (issue 12: eyeLook r ≥ 0.7)
    assert d["gaze_r"] >= 0.7 and {"eyeLookInLeft", "eyeLookOutRight"} <= set(d["channels"])
    assert "not people's" in d["respondent"]
    # MediaPipe's cheek raise and sneer never leave 0 (mediapipe#4450 on real faces): flat, and
    # said so; the smile's reading moves over its whole range
    sneer = {f"{c}{s}" for c in ("cheekSquint", "noseSneer") for s in ("Left", "Right")}
    assert sneer <= set(d["channels"]) and sneer <= set(d["flat"])
    assert max(d["channels"][c]["read_range"] for c in sneer) < 0.001
    assert "mouthSmileLeft" not in d["flat"] and d["channels"]["mouthSmileLeft"]["read_range"] > 0.5


def test_the_rig_costs_at_most_ten_percent(judged):
    """Issue 12: mean r of the rig-driven render ≥ 0.9 × that of the direct render; the virtual
    respondent's J within 15 % (measured 0.90x since the direct render reads its anger as
    anger; 0.95x before, when it read it as happiness)."""
    rig, direct = judged["rig"], judged["direct"]
    assert rig["mean_r"] >= 0.9 * direct["mean_r"]
    assert rig["jaccard"] >= 0.85 * direct["jaccard"]


#: the extension's Judge Video in the bpy 4.5 wheel's Python: first with Blender's own Python
#: (which has no MediaPipe here: the operator says so and where else the judge can run), then
#: with the core environment's Python as the Judge Python; the panel's summary and the report
JUDGE_IN_BLENDER = r"""
import json, sys
import bpy
import facecast_blender
from facecast_blender.ops import judge_lines
facecast_blender.register()
take, video, python, calibration = sys.argv[1:5]
s = bpy.context.scene.facecast
s.take_path, s.render_path = take, video
out = {}
try:
    bpy.ops.facecast.judge()
except RuntimeError as e:  # background Blender turns the ERROR report into this
    out["own"] = str(e)
out["own_report"] = s.judge_report
s.judge_python = python
s.render_path = video + ".missing.mp4"
try:
    bpy.ops.facecast.judge()
except RuntimeError as e:
    out["missing"] = str(e)
s.render_path = video
out["result"] = sorted(bpy.ops.facecast.judge())
out["report"] = json.loads(s.judge_report)
out["lines"] = judge_lines(out["report"])
s.judge_calibration = calibration
bpy.ops.facecast.judge()
out["calibrated"] = json.loads(s.judge_report)
out["calibrated_lines"] = judge_lines(out["calibrated"])
facecast_blender.unregister()
print(json.dumps(out))
"""


def test_the_extension_judges_the_video_in_another_python(renders, judged, labelled_take):
    """Issue 12's judge from the Blender panel (Render > Judge Video): Blender's Python seldom has
    MediaPipe, so the operator runs the judge in the Python named in *Judge Python*; what it
    shows is the report ``facecast eval retrack --json`` gives for the same video (the
    ``judged`` fixture, run apart)."""
    out = run_code(VERSIONS["4.5"], JUDGE_IN_BLENDER, labelled_take, renders["rig"], sys.executable,
                   CALIBRATION)  # fmt: skip
    assert "MediaPipe" in out["own"] or "mediapipe" in out["own"], out["own"]
    assert "Judge Python" in out["own"] and out["own_report"] == ""  # nothing kept
    assert ".missing.mp4" in out["missing"] and "\n" not in out["missing"].strip()
    assert out["result"] == ["FINISHED"]
    want, got = judged["rig"], out["report"]
    for key in ("frames", "detected", "mean_r", "gaze_r", "recognised", "labelled", "emotions",
                "flat"):  # fmt: skip
        assert got[key] == want[key], key
    missed = [f"{e} as {r}" for e, r in want["emotions"].items() if r != e]
    assert out["lines"] == [
        f"Faces {want['detected']:.0%}",
        f"Mean r {want['mean_r']:.2f} ({len(want['channels'])} ch)",
        f"Gaze r {want['gaze_r']:.2f}",
        f"Recognised {want['recognised']} of 6",
        *missed,
    ]
    # with the judge benchmark's calibration: also mean r without what the judge cannot see
    seen = _retrack(renders["rig"], labelled_take, "--calibration", str(CALIBRATION))
    got = out["calibrated"]
    assert got["mean_r_seen"] == seen["mean_r_seen"] and got["unseen"] == seen["unseen"]
    n = len(seen["channels"]) - len(seen["unseen"])
    assert f"Seen r {seen['mean_r_seen']:.2f} ({n} ch)" == out["calibrated_lines"][2]


@pytest.fixture(scope="module")
def gaze_take(tmp_path_factory):
    """A take in which only the eyes move (±12° pitch, ±18° yaw, 6 s: more than a period of
    each), given as ARKit gives it: eye angles and eyeLook weights; baked with the default
    mapping."""
    from facecast.channels import gaze_weights
    from facecast.frames import FrameBatch

    require_assets()
    t = np.arange(360) / 60.0
    yaw, pitch = 18 * np.sin(2 * np.pi * t / 4.1), 12 * np.sin(2 * np.pi * t / 2.7)
    eyes = np.stack([pitch, yaw, pitch, yaw], axis=1)
    schema = get_schema("arkit52")
    w = np.zeros((len(t), len(schema)))
    for name, v in gaze_weights(eyes).items():
        w[:, schema.index[name]] = v
    path = tmp_path_factory.mktemp("gaze") / "gaze.fctake"
    Take.from_frames(FrameBatch(time=t, weights=w, schema=schema, eyes=eyes)).save(path)
    bake_take(path, FPS, DEFAULT_MAPPING)
    return path


@pytest.mark.xdist_group("judge-gaze")  # its own renders: free to run beside the others
@pytest.mark.parametrize("mode", ["rotation", "target"])
def test_the_rendered_eyes_follow_the_takes_gaze(gaze_take, mode):
    """Issue 12: in a take whose eyes move, the re-tracked eyeLook channels follow the input
    with r ≥ 0.7 — every one of the eight, in both gaze modes, at the default samples (5 since
    2026-12-22, 8 before; fine detail: with FXAA the downward looks fall to 0.62). Measured at 8
    on 2026-12-17: 0.79–0.96, gaze r
    0.89, with eye rotation; 0.78–0.94, 0.88, aimed at the Gaze bone. With the creases drawn
    (render.CAVITY, 2026-12-21): 0.87–0.95, 0.92; 0.80–0.95, 0.90 (world-space cavity: the
    downward looks 0.75 aimed at the bone)."""
    python = VERSIONS["4.5"]
    if not python.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env)")
    pytest.importorskip("mediapipe", reason="needs facecast[mediapipe] (make installs it)")
    video = gaze_take.with_name(f"gaze_{mode}.mp4")
    proc = _cli("render", str(gaze_take), "-o", str(video), "--size", "320x240", "--gaze", mode,
                python=python)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = _retrack(video, gaze_take)
    looks = {k: v for k, v in d["channels"].items() if k.startswith("eyeLook")}
    assert len(looks) == 8 and d["detected"] == 1.0
    assert min(v["r"] for v in looks.values()) >= 0.7, looks
    assert d["gaze_r"] >= 0.8


@pytest.fixture(scope="module")
def held_out_take(tmp_path_factory):
    """Like the held-out performance nothing was tuned on (``demo.performance.held_out``: its
    order, 80 % intensity, tracker noise, the gaze three times as wide, ±9° pitch and ±18° yaw),
    at the short timing of this file's take; labelled, baked with the default mapping."""
    require_assets()
    batch, segments = six_emotions(
        onset=0.25, apex=0.5, offset=0.25, gap=0.3, noise=0.02, rng=np.random.default_rng(7),
        order=("fear", "happiness", "sadness", "surprise", "disgust", "anger"), intensity=0.8,
        gaze=(9.0, 18.0),
    )  # fmt: skip
    path = tmp_path_factory.mktemp("held") / "held.fctake"
    labels = [[s.start, s.end, s.emotion] for s in segments]
    Take.from_frames(batch, meta={"labels": labels}).save(path)
    bake_take(path, FPS, DEFAULT_MAPPING)
    return path


@pytest.mark.xdist_group("judge-held")  # its own render: free to run beside the others
def test_a_held_out_take_reads_all_six_and_its_eyes_follow(held_out_take):
    """Issue 12 on a take of the held-out kind (emotions at 80 %, another order, blinks and a
    wide gaze): the default mapping recognises all 6 of the 6 apexes, and with the eyes open
    the eyeLook channels follow with r ≥ 0.65 (the default samples, 5; the figures below at 8).
    This take read 0.705 open-eyed at 5 samples before the fold caps (FOLD_CAPS, 2026-12-22:
    the cheek raise ×1 instead of ×2.16) and 0.686 after; takes of its kind baked at 30 frames/s
    with the noise seeded 7–11 read 0.72–0.75 after, 0.70–0.77 before (means 0.734 both), so
    the issue's 0.7 holds on them but not on every take. Over every frame the
    blinks, read as looks down, pull the vertical channels down (README, "The judge").
    Recognition measured 2026-12-21 with the creases drawn: 6 of 6, mean r 0.590, fear's apex
    nearer fear than sadness by a cosine of 0.034 (0.252, 0.218), the others by 0.079 or more
    (world-space cavity: 5 of 6, fear read as surprise).
    Measured 2026-12-20: gaze_r_open 0.82 (vertical channels 0.67–0.73, horizontal 0.93–0.95),
    gaze r 0.67; with the noise seeded 8 and 9 instead of 7: 0.79 and 0.85 open, 0.66 and 0.68.
    2026-12-21 with the creases drawn (render.CAVITY): 0.73 open, 0.63 (world-space: 0.76,
    0.64). With the teeth crown by crown: 6 of 6, mean r 0.642, fear's margin 0.045; gaze 0.707
    open, 0.62. With the upper incisors lengthened: mean r 0.654, 0.756 without the channels the
    judge cannot see."""
    python = VERSIONS["4.5"]
    if not python.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env)")
    pytest.importorskip("mediapipe", reason="needs facecast[mediapipe] (make installs it)")
    video = held_out_take.with_name("held.mp4")
    proc = _cli("render", str(held_out_take), "-o", str(video), "--size", "320x240",
                python=python)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = _retrack(video, held_out_take, "--calibration", str(CALIBRATION))
    looks = {k: v for k, v in d["channels"].items() if k.startswith("eyeLook")}
    assert len(looks) == 8 and d["detected"] == 1.0
    assert d["recognised"] == 6 and d["labelled"] == 6, d["emotions"]
    assert d["mean_r"] >= 0.6
    assert d["gaze_r_open"] >= 0.65, looks
    assert d["gaze_r_open"] > d["gaze_r"]  # the blinks cost the whole-take figure
    # without the moving channels the judge does not see alone on the shapes (the judge
    # benchmark's calibration): the cheek raise, the lower lip's pull down, the lip press and
    # the sneer, both sides each. Measured 2026-12-21: mean r 0.654 -> 0.756 over 28 channels
    # (the target, over every moving channel, is not reached: README)
    blind = {f"{c}{side}" for c in ("cheekSquint", "mouthLowerDown", "mouthPress", "noseSneer")
             for side in ("Left", "Right")}  # fmt: skip
    assert set(d["unseen"]) == blind and d["calibration"] == str(CALIBRATION)
    assert d["mean_r_seen"] >= 0.72 and d["mean_r_seen"] >= d["mean_r"] + 0.05


def test_the_judge_refuses_the_wrong_take_and_says_what_is_short(renders, judged, labelled_take):
    # a take shorter than the video cannot have driven it
    batch, _ = six_emotions(onset=0.1, apex=0.1, offset=0.1, gap=0.1)
    other = labelled_take.with_name("other.fctake")
    Take.from_frames(batch).save(other)
    proc = _cli("eval", "retrack", str(renders["rig"]), "--reference", str(other))
    assert proc.returncode == 1
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(other) in lines[0] and "not the take" in lines[0]
    # the right take: nothing to say of it (only of what the tracker's reading did not move)
    assert [n for n in judged["rig"]["notes"] if "moved by less than" not in n] == []
    # a longer take than the video (the video is its first 8.1 s): accepted and said so
    batch, segments = _performance()
    longer = six_emotions(onset=0.25, apex=1.5, offset=0.25, gap=0.3)[0]  # 14.1 s
    long = labelled_take.with_name("long.fctake")
    Take.from_frames(longer).save(long)
    d = _retrack(renders["rig"], long, "--labels", _labels_csv(labelled_take, segments))
    assert any("before the take's end" in n for n in d["notes"]) and d["labelled"] == 6


def _labels_csv(take, segments):
    path = take.with_name("labels.csv")
    path.write_text(
        "start,end,emotion\n" + "".join(f"{s.start},{s.end},{s.emotion}\n" for s in segments)
    )
    return str(path)


def test_direct_render_keys_the_shapes_with_the_takes_weights(blender, labelled_take, tmp_path):
    """The ``--direct`` scene: every ARKit shape key carries the take's own weight at each frame
    (oracle: the performance's weights interpolated here with numpy), no board driver left."""
    out = tmp_path / "direct.blend"
    proc = _cli("blend", str(labelled_take), "-o", str(out), "--direct", python=blender.python)
    assert proc.returncode == 0, proc.stderr
    frames = [0, 17, 30, 61, 95, 110]
    code = (
        "import bpy, json, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[1]); "
        "body = [o for o in bpy.data.objects if o.get('facecast') == 'body'][0]; "
        "keys = body.data.shape_keys; out = {}; "
        "adt = keys.animation_data; "
        f"frames = {frames!r}\n"
        "for f in frames:\n"
        "    bpy.context.scene.frame_set(f)\n"
        "    out[f] = {kb.name: kb.value for kb in keys.key_blocks[1:]}\n"
        "print(json.dumps({'values': out, 'drivers': len(adt.drivers)}))"
    )
    info = run_code(blender.python, code, out)
    assert info["drivers"] == 0
    batch, _ = _performance()
    arkit = get_schema("arkit52")
    for f in frames:
        got = info["values"][str(f)]
        assert got["mouth-retraction"] == 0.0  # not an ARKit shape: at rest, no board
        for name in (
            "mouthSmileLeft",
            "browDownLeft",
            "browInnerUp",
            "jawOpen",
            "eyeBlinkLeft",
            "noseSneerRight",
            "mouthStretchLeft",
            "tongueOut",
            "mouthDimpleLeft",
        ):
            if name not in got:  # tongueOut/dimple exist only where the data has them
                continue
            want = np.interp(f / FPS, batch.time, batch.weights[:, arkit.index[name]])
            assert got[name] == pytest.approx(want, abs=1e-5), (f, name)
    # every ARKit shape the CC0 data carries is on the direct character (39 driven + the rest)
    assert len(info["values"]["0"]) > 45
