"""The calibration take (each ARKit channel alone) and the judge's per-channel reading of it,
against tracker readings built by hand with known gains, cross-talk and delays."""

import itertools

import numpy as np
import pytest

from facecast.channels import GAZE_CHANNELS, get_schema
from facecast.demo.performance import calibration
from facecast.errors import FacecastError
from facecast.evaluation.retrack import visibility
from facecast.frames import FrameBatch

ARKIT = get_schema("arkit52")


def test_each_channel_moves_alone_to_its_peak():
    batch, pulses = calibration(fps=30.0)
    # all 52 but the eight eyeLook channels and tongueOut, in the schema's order
    expected = [c for c in ARKIT.channels if c not in GAZE_CHANNELS and c != "tongueOut"]
    assert [p.channel for p in pulses] == expected and len(expected) == 43
    w = batch.weights
    for p in pulses:
        k = ARKIT.index[p.channel]
        inside = (batch.time >= p.start) & (batch.time <= p.end)
        others = np.delete(w[inside], k, axis=1)
        assert others.max() == 0.0  # nothing else moves while this channel does
        hold = (batch.time >= p.apex_start) & (batch.time <= p.apex_end)
        assert np.allclose(w[hold, k], 1.0)
        assert w[~inside, k].max() == 0.0
    # pulses never overlap and leave rest between them
    assert all(a.end < b.start for a, b in itertools.pairwise(pulses))
    assert (w.max(axis=1) == 0.0).sum() > 3 * len(pulses)
    assert np.allclose(batch.eyes, 0.0) and np.allclose(batch.head_rotation, [1, 0, 0, 0])


def test_calibration_refuses_unknown_channels_and_peaks():
    with pytest.raises(FacecastError, match="jawWide"):
        calibration(channels=("jawOpen", "jawWide"))
    with pytest.raises(FacecastError, match="none given"):
        calibration(channels=())
    with pytest.raises(FacecastError, match="peak"):
        calibration(peak=1.5)
    batch, _ = calibration(channels=("jawOpen",), peak=0.6)
    assert batch.weights.max() == pytest.approx(0.6)


def _observed(ref: FrameBatch, w: np.ndarray) -> FrameBatch:
    return FrameBatch(time=ref.time, weights=np.clip(w, 0, 1), schema=ARKIT)


def test_visibility_reads_gain_cross_talk_and_blindness():
    chans = ("jawOpen", "mouthSmileLeft", "browInnerUp", "cheekSquintLeft")
    ref, _ = calibration(fps=30.0, channels=chans)
    r = ref.weights.astype(np.float64)
    ix = ARKIT.index
    obs = np.full_like(r, 0.05)  # the tracker's reading of the face at rest
    obs[:, ix["jawOpen"]] += 0.8 * r[:, ix["jawOpen"]]
    obs[:, ix["mouthSmileLeft"]] += 0.5 * r[:, ix["mouthSmileLeft"]]
    obs[:, ix["mouthSmileRight"]] += 0.4 * r[:, ix["mouthSmileLeft"]]  # cross-talk
    # browInnerUp: the tracker never moves (blind); cheekSquintLeft answers the smile instead
    obs[:, ix["cheekSquintLeft"]] += 0.6 * r[:, ix["mouthSmileLeft"]]
    v = visibility(_observed(ref, obs), ref)
    c = v.channels
    assert list(c) == list(chans)  # take order; only the channels that move
    assert c["jawOpen"]["verdict"] == "seen" and c["jawOpen"]["r"] > 0.999
    assert c["jawOpen"]["response"] == pytest.approx(0.8, abs=0.01)
    assert c["jawOpen"]["also"] == {}
    assert c["mouthSmileLeft"]["response"] == pytest.approx(0.5, abs=0.01)
    assert c["mouthSmileLeft"]["also"]["mouthSmileRight"] == pytest.approx(0.4, abs=0.01)
    assert c["mouthSmileLeft"]["also"]["cheekSquintLeft"] == pytest.approx(0.6, abs=0.01)
    assert list(c["mouthSmileLeft"]["also"]) == ["cheekSquintLeft", "mouthSmileRight"]
    assert c["browInnerUp"]["verdict"] == "unseen" and c["browInnerUp"]["response"] == 0.0
    # its reading rises with another channel, never with its own
    assert c["cheekSquintLeft"]["verdict"] == "unseen" and c["cheekSquintLeft"]["r"] < 0.3
    assert abs(c["cheekSquintLeft"]["response"]) < 1e-9
    assert v.verdicts("seen") == ["jawOpen", "mouthSmileLeft"]
    d = v.as_dict()
    assert d["unseen"] == ["browInnerUp", "cheekSquintLeft"] and d["detected"] == 1.0


def test_visibility_finds_a_delay_and_a_faint_channel():
    chans = ("jawOpen", "eyeBlinkLeft", "browDownLeft", "eyeWideLeft")
    ref, _ = calibration(fps=30.0, channels=chans)
    r = ref.weights.astype(np.float64)
    ix = ARKIT.index
    obs = np.zeros_like(r)
    obs[3:, ix["jawOpen"]] = 0.7 * r[:-3, ix["jawOpen"]]  # the tracker three frames late
    obs[:, ix["eyeBlinkLeft"]] = r[:, ix["eyeBlinkLeft"]]
    # browDownLeft: a faint trace of the input under the tracker's own noise
    rng = np.random.default_rng(7)
    k = ix["browDownLeft"]
    obs[:, k] = 0.08 * r[:, k] + rng.normal(0.3, 0.06, len(r))
    # eyeWideLeft: followed exactly but by a twentieth of the input: it hardly moves
    obs[:, ix["eyeWideLeft"]] = 0.05 * r[:, ix["eyeWideLeft"]]
    v = visibility(_observed(ref, obs), ref)
    wide = v.channels["eyeWideLeft"]
    assert wide["r"] > 0.999 and wide["response"] == pytest.approx(0.05, abs=0.005)
    assert wide["verdict"] == "faint"
    jaw = v.channels["jawOpen"]
    assert jaw["lag"] == -3 and jaw["r"] > 0.999 and jaw["verdict"] == "seen"
    brow = v.channels["browDownLeft"]
    expected_r = np.corrcoef(obs[:, k], r[:, k])[0, 1]  # NumPy's r of the same two series
    assert brow["r"] == pytest.approx(expected_r, abs=0.05)
    assert 0.3 <= expected_r < 0.5 and brow["verdict"] == "faint"


def test_lost_face_frames_are_left_out():
    ref, _ = calibration(fps=30.0, channels=("jawOpen",))
    obs = ref.weights.astype(np.float64).copy()
    tracked = np.ones(len(ref), bool)
    tracked[::4] = False
    obs[~tracked] = 0.9  # what a lost frame would read, if it were counted
    v = visibility(FrameBatch(time=ref.time, weights=obs, schema=ARKIT, tracked=tracked), ref)
    assert v.detected == pytest.approx(tracked.mean(), abs=1e-3)
    assert v.channels["jawOpen"]["r"] > 0.999
    assert v.channels["jawOpen"]["response"] == pytest.approx(1.0, abs=0.01)


def test_the_command_refuses_bad_channels_and_mappings_before_making_anything(tmp_path):
    import subprocess
    import sys

    for args, expected in (
        (["--channels", "jawOpen,jawWide"], "jawWide"),
        (["--channels", " , "], "none given"),
        (["--mapping", "no-such-mapping"], "no-such-mapping"),
        (["--size", "10x10"], "--size"),
    ):
        out = tmp_path / "cal"
        proc = subprocess.run(
            [sys.executable, "-m", "facecast", "eval", "calibrate", str(out), *args],
            capture_output=True, text=True,
        )  # fmt: skip
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert proc.returncode == 1 and len(lines) == 1 and expected in lines[0], proc.stderr
        assert "Traceback" not in proc.stderr and not out.exists()


def test_the_reference_face_tool_finds_icts_shape_for_each_arkit_channel(tmp_path):
    """tools/judge_reference_face.py reads an ICT FaceKit checkout (not on a registry, so the
    tool is not run here): its ARKit → ICT file naming, on a folder laid out like ICT's."""
    import sys

    from tests.conftest import ROOT

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from judge_reference_face import ict_files, read_obj
    finally:
        sys.path.remove(str(ROOT / "tools"))
    folder = tmp_path / "FaceXModel"
    folder.mkdir()
    for name in ("eyeBlink_L", "eyeBlink_R", "jawLeft", "browInnerUp_L", "browInnerUp_R",
                 "cheekPuff_L"):  # fmt: skip
        (folder / f"{name}.obj").write_text("v 1 2 3\nv 4 5 6\nf 1 2 1\n")
    assert ict_files("eyeBlinkLeft", folder) == [folder / "eyeBlink_L.obj"]
    assert ict_files("eyeBlinkRight", folder) == [folder / "eyeBlink_R.obj"]
    assert ict_files("jawLeft", folder) == [folder / "jawLeft.obj"]  # ICT's name as it is
    assert ict_files("browInnerUp", folder) == [folder / f"browInnerUp_{s}.obj" for s in "LR"]
    assert ict_files("cheekPuff", folder) == []  # half a pair is not the channel
    assert ict_files("tongueOut", folder) == []
    v, f = read_obj(folder / "jawLeft.obj", faces=True)
    assert v.tolist() == [[1, 2, 3], [4, 5, 6]] and f == [[0, 1, 0]]


def _reference_tool():
    import sys

    from tests.conftest import ROOT

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import judge_reference_face
    finally:
        sys.path.remove(str(ROOT / "tools"))
    return judge_reference_face


def test_the_reference_face_tool_turns_the_eyeballs_by_the_takes_gaze():
    """``--take``: a take whose gaze is in eye angles (as the demo's) is played at 30 frames/s
    with the eyeLook weights ``eval retrack`` reads from those angles, and each eyeball turns by
    them back in degrees: a look up and to the performer's right is the left eye turning
    inwards and the right eye outwards, both upwards."""
    tool = _reference_tool()
    n = 61  # 1 s at 60 frames/s
    eyes = np.zeros((n, 4))
    eyes[:, 0] = eyes[:, 2] = np.linspace(0.0, -7.0, n)  # pitch < 0: up
    eyes[:, 1] = eyes[:, 3] = np.linspace(0.0, 14.0, n)  # yaw > 0: to the performer's right
    batch = FrameBatch(time=np.arange(n) / 60.0, weights=np.zeros((n, len(ARKIT))), schema=ARKIT,
                       eyes=eyes)  # fmt: skip
    t, w, turn = tool.take_weights(batch)
    assert len(t) == 31 and np.allclose(np.diff(t), 1 / 30)
    assert np.allclose(turn[-1], [[7.0, -14.0], [7.0, 14.0]], atol=1e-9)  # [eye][up, outwards]
    assert np.allclose(turn[15], [[3.5, -7.0], [3.5, 7.0]], atol=1e-9)  # resampled halfway
    assert w[-1, ARKIT.index["eyeLookInLeft"]] == pytest.approx(14 / 35)
    assert w[-1, ARKIT.index["eyeLookOutRight"]] == pytest.approx(14 / 35)
    assert w[-1, ARKIT.index["eyeLookUpLeft"]] == pytest.approx(7 / 35)
    assert w[-1, ARKIT.index["eyeLookOutLeft"]] == 0.0


def test_the_reference_face_tool_paints_the_eye_by_angle_from_its_centre():
    """ICT's sclera is denser at the front, so the eyeball's centre is a sphere fit, not a mean;
    each polygon is painted pupil, iris, limbus or sclera by its angle from the forward axis."""
    tool = _reference_tool()
    rng = np.random.default_rng(7)
    centre, radius = np.array([3.1, 3.6, 8.0]), 1.58
    d = rng.normal(size=(400, 3))
    d[:, 2] = np.abs(d[:, 2]) * 3  # crowded at the front, like ICT's
    points = centre + radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    assert np.linalg.norm(points.mean(axis=0) - centre) > 0.5
    assert np.allclose(tool.sphere_centre(points), centre, atol=1e-9)
    angles = (0.0, 10.0, 20.0, 29.0, 45.0, 170.0)  # degrees from +z
    v = np.array([centre + radius * np.array([np.sin(np.radians(a)), 0.0, np.cos(np.radians(a))])
                  for a in angles])  # fmt: skip
    faces = [[k, k, k, -1] for k in range(len(angles))]  # one vertex a polygon: its own angle
    paint = tool.eye_paint(v, faces, centre)
    names = list(tool.EYE_COLOURS)
    assert [names[p] for p in paint] == ["pupil", "pupil", "iris", "limbus", "sclera", "sclera"]


def test_the_reference_face_tool_gives_a_gain_where_the_character_falls_short():
    """``--travel``'s rule for FACE_UNIT_GAINS: a pair's sides by their mean, no gain within
    15 % of the scanned face, at most 2.5; the rule on the measured ratios gives the table's
    values (the sneer and the jaw, which the table leaves out, aside), and within the caps where
    a raised shape folds the skin (FOLD_CAPS) the gains applied."""
    from facecast.character.assets import FACE_UNIT_GAINS, FOLD_CAPS, TRAVEL_GAINS

    tool = _reference_tool()
    got = tool.gains_by_rule({"browOuterUpLeft": 2.20, "browOuterUpRight": 1.95, "jawOpen": 1.10,
                              "mouthShrugLower": 2.65, "eyeWideLeft": 0.59, "mouthFunnel": 1.22,
                              "cheekSquintLeft": 1.64})  # fmt: skip
    assert got == {"browOuterUpLeft": 2.08, "browOuterUpRight": 2.08, "jawOpen": 1.0,
                   "mouthShrugLower": 2.5, "eyeWideLeft": 1.0, "mouthFunnel": 1.22,
                   "cheekSquintLeft": 1.64}  # fmt: skip
    # the ratios `--travel` measured on 2026-12-21 (its table, rounded) give the shipped table
    measured = {"browInnerUp": 1.73, "browOuterUpLeft": 2.20, "browOuterUpRight": 1.95,
                "cheekPuff": 1.85, "cheekSquintLeft": 1.64, "cheekSquintRight": 2.68,
                "mouthFunnel": 1.22, "mouthLeft": 2.29, "mouthRight": 2.36,
                "mouthLowerDownLeft": 1.73, "mouthLowerDownRight": 1.20, "mouthRollLower": 1.79,
                "mouthShrugLower": 2.65, "mouthShrugUpper": 1.60, "mouthStretchLeft": 1.32,
                "mouthStretchRight": 1.32, "mouthUpperUpLeft": 1.66, "mouthUpperUpRight": 2.13,
                "browDownLeft": 1.12, "browDownRight": 1.14, "mouthPressLeft": 0.46}  # fmt: skip
    rule = {c: g for c, g in tool.gains_by_rule(measured).items() if g != 1.0}
    assert rule == pytest.approx(TRAVEL_GAINS, abs=0.011)
    capped = {c: min(g, FOLD_CAPS.get(c, g)) for c, g in rule.items()}
    capped = {c: g for c, g in capped.items() if g != 1.0}
    assert capped == pytest.approx(FACE_UNIT_GAINS, abs=0.011)
    assert FACE_UNIT_GAINS["mouthLeft"] == 1.4 and "cheekSquintLeft" not in FACE_UNIT_GAINS
    # the press without its smile (FACE_UNIT_WITHOUT) falls short of the scanned face's travel
    # (re-measured the same day: 1.52 and 1.40), which the rule would raise; left out of the
    # table by decision, as the sneer is: raised it reads as a lip stretch, never as a press
    pressed = tool.gains_by_rule({**measured, "mouthPressLeft": 1.52, "mouthPressRight": 1.40})
    assert pressed["mouthPressLeft"] == pressed["mouthPressRight"] == 1.46
    assert "mouthPressLeft" not in TRAVEL_GAINS and "mouthPressRight" not in TRAVEL_GAINS
