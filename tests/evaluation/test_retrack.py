"""The judge's comparison (``facecast.evaluation.retrack.compare``) on readings built by hand, so
every figure has an oracle: a reading that is the reference itself, late by a known lag, must
give r = 1 at that lag; the virtual respondent's Jaccard against the ideal table is
``m / (12 − m)`` for one rating per scale (``m`` = scales rated as the ideal rates them)."""

import json

import numpy as np
import pytest

from facecast.channels import GAZE_CHANNELS, get_schema
from facecast.demo.performance import EMOTIONS, prototypes, six_emotions
from facecast.errors import FacecastError
from facecast.evaluation.retrack import (
    FLAT_READING,
    Label,
    compare,
    read_calibration,
    read_labels,
    take_labels,
)
from facecast.frames import FrameBatch

ARKIT = get_schema("arkit52")
MP = get_schema("mediapipe52")


def _reading(weights_arkit: np.ndarray, fps: float, tracked=None) -> FrameBatch:
    """What a tracker would report, as mediapipe52 frames (the names are ARKit's)."""
    w = np.zeros((len(weights_arkit), len(MP)), np.float32)
    for name, k in ARKIT.index.items():
        if name in MP.index:
            w[:, MP.index[name]] = weights_arkit[:, k]
    n = len(w)
    return FrameBatch(
        time=np.arange(n) / fps,
        weights=w,
        schema=MP,
        tracked=np.ones(n, bool) if tracked is None else tracked,
    )


def _gaze_by_hand(eyes: np.ndarray) -> dict[str, np.ndarray]:
    """ARKit's eyeLook weights for eye angles (degrees), written out: a weight of 1 at 35°;
    looking to the performer's right (positive yaw) is the left eye's In and the right eye's
    Out; looking down (positive pitch) is Down."""
    lp, ly, rp, ry = (eyes[:, i] / 35.0 for i in range(4))
    pos = lambda v: np.clip(v, 0.0, 1.0)  # noqa: E731
    return {
        "eyeLookInLeft": pos(ly), "eyeLookOutLeft": pos(-ly), "eyeLookDownLeft": pos(lp),
        "eyeLookUpLeft": pos(-lp), "eyeLookOutRight": pos(ry), "eyeLookInRight": pos(-ry),
        "eyeLookDownRight": pos(rp), "eyeLookUpRight": pos(-rp),
    }  # fmt: skip


def _at(batch: FrameBatch, t: np.ndarray) -> np.ndarray:
    """The reference's ARKit weights at times ``t``, its gaze as eyeLook weights."""
    w = batch.weights_in("arkit52").astype(np.float64)
    for name, v in _gaze_by_hand(batch.eyes).items():
        if np.ptp(w[:, ARKIT.index[name]]) == 0:
            w[:, ARKIT.index[name]] = v
    return np.stack([np.interp(t, batch.time, w[:, k]) for k in range(len(ARKIT))], 1)


@pytest.fixture(scope="module")
def performance():
    batch, segments = six_emotions()  # 60 fps, the demo's take
    labels = [Label(s.start, s.end, s.emotion) for s in segments]
    return batch, labels


def test_a_late_exact_reading_has_r_1_at_its_lag(performance):
    ref, labels = performance
    fps, late = 30.0, 2
    n = int(ref.time[-1] * fps) + 1
    t = np.arange(n) / fps
    obs = _reading(_at(ref, np.clip(t - late / fps, 0, None)), fps)
    rep = compare(obs, ref, fps=fps, labels=labels)
    # the moving channels are those the prototypes move by ≥ 0.1, the blinks, and the gaze's
    # sideways look (6° of yaw is 0.17; 3° of pitch, 0.09, is below the threshold)
    expected = {c for p in prototypes().values() for c, w in p.items() if w >= 0.1}
    expected |= {"eyeBlinkLeft", "eyeBlinkRight"}
    gaze = {"eyeLookInLeft", "eyeLookOutLeft", "eyeLookInRight", "eyeLookOutRight"}
    assert set(rep.channels) == expected | gaze
    for name, c in rep.channels.items():
        assert c["lag"] == -late, name
        assert c["r"] > 0.999 and c["mae"] < 1e-3, (name, c)
    assert rep.detected == 1.0 and rep.mean_r > 0.999 and rep.gaze_r > 0.999
    assert rep.emotions == {e: e for e in EMOTIONS} and rep.recognised == 6
    assert not rep.notes  # the demo take carries eyeLook weights beside its eye angles


def test_gaze_weights_follow_apples_on_a_real_take(testdata):
    """On a real Live Link Face take, which carries both, the eyeLook weights facecast derives
    from the eye angles follow the ones Apple computed: same sides, same directions."""
    from facecast.evaluation.retrack import gaze_weights
    from facecast.formats import read_frames

    take = read_frames(testdata / "llf_take_alex_rom_3_excerpt60.csv")
    got = gaze_weights(take.eyes)
    rec = take.weights_in("arkit52")
    for side in ("Left", "Right"):
        for a, b in (("Out", "In"), ("Up", "Down")):
            mine = got[f"eyeLook{a}{side}"] - got[f"eyeLook{b}{side}"]
            apple = (
                rec[:, ARKIT.index[f"eyeLook{a}{side}"]] - rec[:, ARKIT.index[f"eyeLook{b}{side}"]]
            )
            assert np.corrcoef(mine, apple)[0, 1] > 0.99, (side, a)
            # the same scale (Apple's weights carry an offset, ~0.1 of "in" looking ahead)
            assert 0.8 < np.polyfit(mine, apple, 1)[0] < 1.25, (side, a)


def test_the_gaze_is_judged_from_the_eye_angles_and_a_mirrored_look_fails(performance):
    ref, _ = performance
    fps = 30.0
    eyes = ref.eyes.copy()
    eyes[:, 1] = eyes[:, 3] = 20.0 * np.sin(2 * np.pi * ref.time / 3.0)  # looks left and right
    eyes[:, 0] = eyes[:, 2] = 10.0 * np.sin(2 * np.pi * ref.time / 2.0)  # and up and down
    w_angles = ref.weights.copy()  # a take whose gaze is in its eye angles only (FaceShift's)
    w_angles[:, [ref.schema.index[c] for c in GAZE_CHANNELS]] = 0.0
    moving = FrameBatch(time=ref.time, weights=w_angles, schema=ref.schema, eyes=eyes)
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    good = compare(_reading(_at(moving, t), fps), moving, fps=fps)
    looks = {c for c in good.channels if c.startswith("eyeLook")}
    assert len(looks) == 8 and good.gaze_r > 0.999
    assert any("gaze is its eye angles" in n for n in good.notes)
    w = _at(moving, t)  # a character whose eyes turn the wrong way
    for a, b in (("InLeft", "OutLeft"), ("InRight", "OutRight")):
        ia, ib = ARKIT.index[f"eyeLook{a}"], ARKIT.index[f"eyeLook{b}"]
        w[:, [ia, ib]] = w[:, [ib, ia]]
    bad = compare(_reading(w, fps), moving, fps=fps)
    sideways = [
        bad.channels[f"eyeLook{c}"]["r"] for c in ("InLeft", "OutLeft", "InRight", "OutRight")
    ]
    assert max(sideways) < 0 and bad.gaze_r < 0.5
    # a reference that carries eyeLook weights itself is judged on them, not on its angles
    w_ref = w_angles.copy()
    w_ref[:, ARKIT.index["eyeLookUpLeft"]] = 0.5 + 0.5 * np.sin(ref.time)
    own = FrameBatch(time=ref.time, weights=w_ref, schema=ARKIT, eyes=eyes)
    rep = compare(_reading(_at(own, t), fps), own, fps=fps)
    assert not any("eye angles" in n for n in rep.notes)
    assert "eyeLookOutLeft" not in rep.channels and "eyeLookUpLeft" in rep.channels


def test_the_open_eyed_gaze_leaves_out_the_blinks_a_tracker_reads_as_a_look_down(performance):
    """A reading that follows the gaze exactly but for the blinks, where it reads the closing
    lids as a look down (what MediaPipe does: eval calibrate): gaze_r suffers, gaze_r_open —
    the frames where the reference's eyes are open, two frames either side of a blink left out
    — is the exact reading's 1, and it leaves out exactly those frames."""
    ref, _ = performance
    fps = 30.0
    eyes = ref.eyes.copy()
    eyes[:, 0] = eyes[:, 2] = 10.0 * np.sin(2 * np.pi * ref.time / 2.0)  # up and down
    weights = ref.weights.copy()  # the gaze in the eye angles only
    weights[:, [ref.schema.index[c] for c in GAZE_CHANNELS]] = 0.0
    moving = FrameBatch(time=ref.time, weights=weights, schema=ref.schema, eyes=eyes)
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    w = _at(moving, t)
    blink = np.maximum(w[:, ARKIT.index["eyeBlinkLeft"]], w[:, ARKIT.index["eyeBlinkRight"]])
    assert (blink >= 0.1).sum() > 10  # the demo blinks between emotions
    for name in ("eyeLookDownLeft", "eyeLookDownRight"):
        w[:, ARKIT.index[name]] = np.maximum(w[:, ARKIT.index[name]], 0.9 * blink)
    rep = compare(_reading(w, fps), moving, fps=fps)
    down = rep.channels["eyeLookDownLeft"]
    assert down["r"] < 0.8 and down["r_open"] > 0.999
    assert rep.channels["eyeLookInLeft"]["r_open"] > 0.999  # untouched channels stay exact
    assert rep.gaze_r < rep.gaze_r_open and rep.gaze_r_open > 0.999
    assert "r_open" not in rep.channels["jawOpen"] and rep.as_dict()["gaze_r_open"] > 0.999
    # the oracle: r over the open frames, computed by hand (closed = blink ≥ 0.1, ± 2 frames)
    closed = np.zeros(len(t), bool)
    for i in np.flatnonzero(blink >= 0.1):
        closed[max(i - 2, 0) : i + 3] = True
    k = ARKIT.index["eyeLookUpLeft"]
    noisy = w.copy()
    noisy[:, k] = np.clip(noisy[:, k] + np.random.default_rng(1).normal(0, 0.05, len(t)), 0, 1)
    rep2 = compare(_reading(noisy, fps), moving, fps=fps, max_lag=0)
    want = np.corrcoef(noisy[~closed, k], _at(moving, t)[~closed, k])[0, 1]
    assert rep2.channels["eyeLookUpLeft"]["r_open"] == pytest.approx(want, abs=1e-4)


def _oracle_jaccard(levels: dict[str, int], intended: str) -> float:
    m = sum(1 for e, lv in levels.items() if lv == (5 if e == intended else 0))
    return m / (12 - m)


def test_the_virtual_respondent_rates_and_scores_by_hand(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    rep = compare(_reading(_at(ref, t), fps), ref, fps=fps, labels=labels)
    protos = {e: np.array([prototypes()[e].get(c, 0.0) for c in ARKIT.channels]) for e in EMOTIONS}
    by = {}
    for seg in rep.segments:
        e = seg["emotion"]
        # the apex reading is the prototype itself: the intended scale is rated 5 and every
        # other scale by how much of its prototype the intended one carries (projection)
        want = {
            r: int(np.rint(5 * np.clip(protos[e] @ protos[r] / (protos[r] @ protos[r]), 0, 1)))
            for r in EMOTIONS
        }
        assert seg["ratings"] == want, e
        assert seg["ratings"][e] == 5
        by[e] = _oracle_jaccard(want, e)
        assert rep.jaccard_by_emotion[e] == pytest.approx(by[e], abs=1e-4)
    assert rep.jaccard == pytest.approx(np.mean(list(by.values())), abs=1e-4)


def test_each_segment_keeps_its_prototype_shown_and_read_at_the_apex(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    w = 0.4 * _at(ref, t)  # a tracker that reads this face's expressions at 0.4
    for side in ("Left", "Right"):
        w[:, ARKIT.index[f"browDown{side}"]] = 0.0  # and never sees the brows lowered
    w[:, ARKIT.index["eyeSquintLeft"]] += 0.2  # and reads one eye as narrowed even at rest
    rep = compare(_reading(w, fps), ref, fps=fps, labels=labels)
    assert len(rep.segments) == 6
    for seg in rep.segments:
        proto = prototypes()[seg["emotion"]]
        assert set(seg["apex"]) == set(proto), seg["emotion"]
        for ch, v in seg["apex"].items():
            # the apex frames hold the expression at >= 90 % of its peak (the module's rule)
            assert 0.9 * proto[ch] - 1e-4 <= v["shown"] <= proto[ch] + 1e-4, (seg["emotion"], ch)
            want = 0.0 if ch.startswith("browDown") else 0.4 * v["shown"]  # rest subtracted
            assert v["read"] == pytest.approx(want, abs=2e-3), (seg["emotion"], ch)
    # the printout: a line per segment under the table, the sides of a pair as one
    assert "sadness: browInnerUp 0.70→0.28, mouthFrown 0.60→0.24, browDown 0.30→0.00" in (
        printed(rep)
    )


def test_the_channels_a_calibration_found_unseen_are_left_out_of_a_second_mean(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    w = _at(ref, t)  # a tracker that reads every channel exactly
    blind = ("cheekSquintLeft", "cheekSquintRight", "noseSneerLeft")
    for name in blind:
        w[:, ARKIT.index[name]] = 0.02  # but these not at all: a constant reading, r 0
    rep = compare(_reading(w, fps), ref, fps=fps, labels=labels)
    n = len(rep.channels)
    assert set(blind) <= set(rep.channels) and "cheekPuff" not in rep.channels
    assert rep.mean_r == pytest.approx((n - 3) / n, abs=1e-3)
    assert rep.mean_r_seen is None and rep.as_dict()["unseen"] is None  # no calibration given
    # a calibration that also names a channel this take does not move, and misses one it does
    rep.leave_out(["cheekPuff", "cheekSquintLeft", "cheekSquintRight"], "cal.json")
    d = rep.as_dict()
    assert d["unseen"] == ["cheekSquintLeft", "cheekSquintRight"]  # only the moving ones
    assert d["mean_r_seen"] == pytest.approx((n - 3) / (n - 2), abs=1e-3)  # the sneer stays
    assert d["calibration"] == "cal.json"
    rep.leave_out(blind)
    assert rep.mean_r_seen == pytest.approx(1.0, abs=1e-3)
    out = printed(rep)
    assert f"without the 3 the calibration found unseen, mean r over {n - 3} channels 1.000" in (
        out
    )
    assert "(left out: cheekSquintLeft, cheekSquintRight, noseSneerLeft)" in out


def test_a_channel_whose_reading_hardly_moves_is_flat_and_said_so(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    w = _at(ref, t)  # a tracker that reads every channel exactly, but three hardly or not at all
    k = {c: ARKIT.index[c] for c in ("cheekSquintLeft", "noseSneerLeft", "mouthPressLeft")}
    shown = {c: float(np.ptp(w[:, i])) for c, i in k.items()}  # what the take moves them by
    w[:, k["cheekSquintLeft"]] *= 1e-5  # in step with the take, but by a hundred-thousandth
    w[:, k["noseSneerLeft"]] = 0.001  # not at all
    w[:, k["mouthPressLeft"]] *= 0.05  # a twentieth: more than FLAT_READING over the take
    assert shown["mouthPressLeft"] * 0.05 > FLAT_READING > shown["cheekSquintLeft"] * 1e-5
    rep = compare(_reading(w, fps), ref, fps=fps, labels=labels)
    ch = rep.channels
    assert ch["cheekSquintLeft"]["read_range"] == pytest.approx(shown["cheekSquintLeft"] * 1e-5,
                                                                rel=0.05)  # fmt: skip
    assert ch["noseSneerLeft"]["read_range"] == 0.0
    assert ch["mouthPressLeft"]["read_range"] == pytest.approx(shown["mouthPressLeft"] * 0.05,
                                                               rel=0.01)  # fmt: skip
    assert ch["browInnerUp"]["read_range"] == pytest.approx(float(np.ptp(w[:, ARKIT.index[
        "browInnerUp"]])), abs=1e-3)  # fmt: skip
    assert rep.flat == ["cheekSquintLeft", "noseSneerLeft"]  # in the channels' order
    assert rep.as_dict()["flat"] == rep.flat
    # the flat ones stay in mean r: the tiny in-step reading correlates (r 1), the constant not
    assert ch["cheekSquintLeft"]["r"] > 0.99 and ch["noseSneerLeft"]["r"] == 0.0
    assert rep.mean_r == pytest.approx((len(ch) - 1) / len(ch), abs=2e-3)
    note = [n for n in rep.notes if "moved by less than" in n]
    assert note == [f"the tracker's reading of 2 of the {len(ch)} moving channels moved by less "
                    f"than 0.02 (cheekSquintLeft, noseSneerLeft): their r is over its noise, not "
                    f"a reading of the face"]  # fmt: skip
    assert "cheekSquintLeft, noseSneerLeft" in printed(rep)


def _calibration(channels: dict) -> str:
    return json.dumps({"video": "calibration.mp4", "channels": channels})


def test_read_calibration_takes_the_file_or_its_folder_and_names_what_is_wrong(tmp_path):
    good = {"browInnerUp": {"r": 0.9, "verdict": "seen"},
            "mouthFrownLeft": {"r": 0.4, "verdict": "faint"},
            "noseSneerLeft": {"r": 0.0, "verdict": "unseen"},
            "cheekPuff": {"r": -0.1, "verdict": "unseen"}}  # fmt: skip
    (tmp_path / "calibration.json").write_text(_calibration(good))
    assert read_calibration(tmp_path / "calibration.json") == ["noseSneerLeft", "cheekPuff"]
    assert read_calibration(tmp_path) == ["noseSneerLeft", "cheekPuff"]
    cases = {
        "missing.json": (None, "cannot read the calibration", None),
        "text.json": ("not json {", "not JSON", None),
        "list.json": ("[1, 2]", "no channels", "channels"),
        "empty.json": (_calibration({}), "no channels", "channels"),
        "name.json": (_calibration({"smile": {"verdict": "seen"}}), "'smile' is not", "channels"),
        "verdict.json": (_calibration({"browInnerUp": {"verdict": "maybe"}}), "'maybe'",
                         "verdict"),
        "entry.json": (_calibration({"browInnerUp": 0.9}), "verdict None", "verdict"),
    }  # fmt: skip
    for name, (text, message, column) in cases.items():
        path = tmp_path / name
        if text is not None:
            path.write_text(text)
        with pytest.raises(FacecastError) as e:
            read_calibration(path)
        assert e.value.file == str(path) and message in e.value.message, name
        assert e.value.column == column, name


def printed(report) -> str:
    from rich.console import Console

    from facecast.cli.evaluation import print_retrack

    con = Console(record=True, width=200)
    print_retrack(con, report)
    return con.export_text()


def test_a_blank_eyed_rest_reading_is_subtracted_before_recognition(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    w = 0.4 * _at(ref, t)  # a tracker that reads this face's expressions weakly
    for name in ("eyeLookInLeft", "eyeLookOutRight"):  # the judge reads blank eyes as sideways
        w[:, ARKIT.index[name]] = 0.75
    for name, v in prototypes()["sadness"].items():
        w[:, ARKIT.index[name]] += v  # and a character whose face at rest looks sad
    rep = compare(_reading(np.clip(w, 0, 1), fps), ref, fps=fps, labels=labels)
    assert rep.recognised == 6
    assert rep.channels["eyeLookInLeft"]["r"] == 0.0  # a fixed sideways look follows no gaze


def test_a_video_that_starts_later_and_ends_early_is_aligned_and_said(performance):
    ref, labels = performance
    fps, start = 30.0, 3.0
    t = start + np.arange(150) / fps  # 5 s of the 13.6 s take
    rep = compare(_reading(_at(ref, t), fps), ref, fps=fps, start=start, labels=labels)
    assert all(c["lag"] == 0 and c["r"] > 0.999 for c in rep.channels.values())
    assert rep.covered == (3.0, pytest.approx(3.0 + 149 / 30, abs=1e-3))
    assert any("starts 3.00 s into" in n for n in rep.notes)
    assert any("before the take's end" in n for n in rep.notes)
    # only the segments the video shows are judged; the others say so
    shown = {s["emotion"]: s for s in rep.segments}
    assert shown["happiness"].get("note") == "outside the video"
    assert shown["surprise"]["recognised"] == "surprise"


def test_a_video_longer_than_the_take_is_refused(performance):
    ref, _ = performance
    n = int(ref.time[-1] * 30) + 10
    with pytest.raises(FacecastError, match="not the take that drove this video"):
        compare(_reading(np.zeros((n, len(ARKIT))), 30.0), ref, fps=30.0)
    with pytest.raises(FacecastError, match="outside the take"):
        compare(_reading(np.zeros((5, len(ARKIT))), 30.0), ref, fps=30.0, start=99.0)


def test_no_face_anywhere_is_detected_0_not_a_crash(performance):
    ref, labels = performance
    n = 100
    obs = _reading(np.zeros((n, len(ARKIT))), 30.0, tracked=np.zeros(n, bool))
    rep = compare(obs, ref, fps=30.0, labels=labels)
    d = rep.as_dict()
    assert d["detected"] == 0.0 and d["mean_r"] is None and d["channels"] == {}
    assert d["recognised"] == 0 and d["jaccard"] is None
    assert any("no face" in n for n in d["notes"])
    json.dumps(d)  # the report is JSON as it is


def test_frames_without_a_face_are_left_out_of_r(performance):
    ref, labels = performance
    fps = 30.0
    t = np.arange(int(ref.time[-1] * fps) + 1) / fps
    tracked = np.ones(len(t), bool)
    tracked[::3] = False  # a third of the frames: no face, zero weights
    w = _at(ref, t)
    w[~tracked] = 0.0
    rep = compare(_reading(w, fps, tracked), ref, fps=fps, labels=labels)
    assert rep.detected == pytest.approx(tracked.mean(), abs=1e-4)
    assert rep.mean_r > 0.999 and rep.recognised == 6


def test_labels_csv(tmp_path):
    p = tmp_path / "labels.csv"
    p.write_text("start,end,emotion\n0.5,2,happiness\n\n3,4.5,Fear\n")
    assert read_labels(p) == [Label(0.5, 2.0, "happiness"), Label(3.0, 4.5, "fear")]
    for text, where in [
        ("begin,end,emotion\n", "row 1"),
        ("start,end,emotion\n1,x,anger\n", "row 2, column 'end'"),
        ("start,end,emotion\n1,2,joy\n", "row 2, column 'emotion'"),
        ("start,end,emotion\n2,1,anger\n", "row 2, column 'end'"),
        ("start,end,emotion\nnan,1,anger\n", "row 2, column 'start'"),
        ("start,end,emotion\n", "no labelled segments"),
    ]:
        p.write_text(text)
        with pytest.raises(FacecastError) as e:
            read_labels(p)
        assert str(e.value).startswith(str(p)) and where in str(e.value), str(e.value)


def test_take_labels_skip_what_is_not_a_segment():
    meta = {"labels": [[0, 1, "anger"], [2, 1, "fear"], ["x", 3, "joy"], [1, 2], None]}
    assert take_labels(meta) == [Label(0.0, 1.0, "anger")]
    assert take_labels({}) == []


# ---- the command, on real videos (MediaPipe and the bundled model, installed by make) ----


def _cli(*args):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "facecast", "eval", "retrack", *map(str, args)],
        capture_output=True, text=True,
    )  # fmt: skip


@pytest.fixture()
def grey(tmp_path):
    cv2 = pytest.importorskip("cv2", reason="needs facecast[mediapipe]")
    pytest.importorskip("mediapipe", reason="needs facecast[mediapipe]")
    from facecast.sources.mediapipe import find_model

    try:
        find_model()
    except FacecastError as e:
        pytest.skip(str(e))
    path = tmp_path / "grey.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30, (160, 120))
    for i in range(30):
        writer.write(np.full((120, 160, 3), 40 + i, np.uint8))
    writer.release()
    from facecast.takes import Take

    batch, segments = six_emotions()
    take = tmp_path / "take.fctake"
    Take.from_frames(batch, meta={"labels": [[s.start, s.end, s.emotion] for s in segments]}).save(
        take
    )
    return path, take


def test_a_video_without_a_face_reports_detected_0(grey):
    video, take = grey
    proc = _cli(video, "--reference", take, "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["frames"] == 30 and d["detected"] == 0.0 and d["mean_r"] is None
    assert d["recognised"] == 0 and d["jaccard"] is None
    for key in ("frames", "detected", "mean_r", "channels", "emotions", "recognised", "jaccard"):
        assert key in d
    assert d["model"]["bundled"] is True
    human = _cli(video, "--reference", take)
    assert human.returncode == 0 and "face detected in 0.0%" in human.stdout


@pytest.mark.parametrize(
    "args, where",
    [
        (["{tmp}/corrupt.mp4", "--reference", "{take}"], "{tmp}/corrupt.mp4"),
        (["{tmp}/missing.mp4", "--reference", "{take}"], "{tmp}/missing.mp4"),
        (["{video}", "--reference", "{tmp}/missing.fctake"], "{tmp}/missing.fctake"),
        (["{video}", "--reference", "{tmp}/corrupt.mp4"], "{tmp}/corrupt.mp4"),
        (["{video}", "--reference", "{take}", "--model", "{tmp}/no.task"], "{tmp}/no.task"),
        (["{video}", "--reference", "{take}", "--labels", "{tmp}/bad.csv"], "{tmp}/bad.csv"),
        (["{video}", "--reference", "{short}"], "{short}"),
        (["{video}", "--reference", "{take}", "--calibration", "{tmp}/cal.json"], "{tmp}/cal.json"),
    ],
)
def test_bad_input_is_one_line_naming_the_file(grey, tmp_path, args, where):
    video, take = grey
    (tmp_path / "corrupt.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(range(256)) * 4)
    (tmp_path / "bad.csv").write_text("start,end,emotion\n0,1,boredom\n")
    (tmp_path / "cal.json").write_text('{"channels": {"browInnerUp": {"verdict": "maybe"}}}')
    from facecast.takes import Take

    batch, _ = six_emotions()
    short = tmp_path / "short.fctake"
    Take.from_frames(batch.select(slice(0, 30))).save(short)  # 0.48 s, the video is 1 s
    subst = {"{tmp}": str(tmp_path), "{take}": str(take), "{video}": str(video),
             "{short}": str(short)}  # fmt: skip

    def fill(a):
        for k, v in subst.items():
            a = a.replace(k, v)
        return a

    before = sorted(p.name for p in tmp_path.iterdir())
    proc = _cli(*map(fill, args))
    assert proc.returncode == 1, proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and fill(where) in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and not proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_the_judge_runs_here_or_in_another_python_and_says_what_is_wrong(grey, tmp_path):
    """``facecast.app.judge_render`` (the extension's *Judge Video*): in this Python, or in
    another one that has facecast and MediaPipe, the same report; the other Python's failures as
    one line."""
    import shutil
    import sys

    from facecast.app import judge_render

    video, take = grey
    here = judge_render(video, take)
    there = judge_render(video, take, python=sys.executable)
    assert here["frames"] == there["frames"] == 30 and here["detected"] == there["detected"] == 0
    assert set(here) == set(there) and here["labelled"] == there["labelled"] == 6
    with pytest.raises(FacecastError) as e:  # the judge's own error, without the CLI's prefix
        judge_render(tmp_path / "none.mp4", take, python=sys.executable)
    assert str(e.value) == f"{tmp_path / 'none.mp4'}: no such video"
    with pytest.raises(FacecastError) as e:
        judge_render(video, take, python=tmp_path / "python")
    assert e.value.file == str(tmp_path / "python") and "no such Python" in e.value.message
    bare = shutil.which("python3", path="/usr/bin:/bin")  # the system's, without facecast
    if bare and subprocess_fails(bare, "import facecast"):
        with pytest.raises(FacecastError) as e:
            judge_render(video, take, python=bare)
        assert "No module named facecast" in e.value.message and e.value.file == bare


def test_the_judge_reports_each_frame_here_and_in_another_python(grey):
    """``judge_render``'s ``progress`` (the extension's status line): once per frame of the
    video (30, as written), in order, with the total, in this Python and through the other's
    ``--progress-lines``; the report is the same either way."""
    import sys

    from facecast.app import judge_render

    video, take = grey
    reports = []
    for python in (None, sys.executable):
        seen: list[tuple] = []
        reports.append(judge_render(video, take, python=python, progress=_into(seen)))
        assert seen == [(i, 30) for i in range(1, 31)], python
    assert reports[0]["frames"] == reports[1]["frames"] == 30


def _into(seen: list):
    return lambda done, total: seen.append((done, total))


def test_the_judge_stops_when_asked_here_and_in_another_python(grey):
    """``judge_render``'s ``stop`` (the extension's Esc): set from another thread while it
    runs, the judging ends with "judging stopped" long before the video is judged, in this
    Python and in another (whose process is killed, not left running)."""
    import sys
    import threading
    import time

    from facecast.app import judge_render

    video, take = grey
    for python in (None, sys.executable):
        t = time.monotonic()
        judge_render(video, take, python=python)
        whole = time.monotonic() - t
        stop = threading.Event()
        stop.set()  # asked before the first frame: nothing is judged
        t = time.monotonic()
        with pytest.raises(FacecastError, match=r"^judging stopped$"):
            judge_render(video, take, python=python, stop=stop)
        assert time.monotonic() - t < whole, python  # ended early, not after the whole video
    stop = threading.Event()  # asked while the other Python runs (it starts in about 2 s)
    threading.Timer(0.5, stop.set).start()
    t = time.monotonic()
    with pytest.raises(FacecastError, match=r"^judging stopped$"):
        judge_render(video, take, python=sys.executable, stop=stop)
    assert time.monotonic() - t < whole


def subprocess_fails(python: str, code: str) -> bool:
    import subprocess

    return subprocess.run([python, "-c", code], capture_output=True).returncode != 0
