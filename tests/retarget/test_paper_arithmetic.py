"""The paper's arithmetic, pinned with hand-computed values (paper §4, mhx-face-panel.md §9)."""

import math

import numpy as np
import pytest

from facecast.channels import conversion_matrix, get_schema
from facecast.frames import FrameBatch
from facecast.retarget import Retargeter, load_mapping, parse_mapping
from facecast.retarget import retarget as _retarget


def retarget(batch, mapping="paper"):
    """The paper's arithmetic: the ``paper`` preset unless another mapping is given."""
    return _retarget(batch, mapping)


FS = get_schema("faceshift51")


def log35(d):
    return math.copysign(math.log(1 + abs(d)) / math.log(3.5), d)


def frames(rows, tracked=None, schema="faceshift51", **pose):
    """FrameBatch from dicts of channel → weight."""
    sch = get_schema(schema)
    w = np.zeros((len(rows), len(sch)))
    for i, row in enumerate(rows):
        for name, value in row.items():
            w[i, sch.index[name]] = value
    return FrameBatch(
        time=np.arange(len(rows)) / 30, weights=w, schema=sch, tracked=tracked, **pose
    )


def nonzero(result, i=0):
    row = result.values[i]
    return {n: float(v) for n, v in zip(result.channels, row, strict=True) if v and n != "head.qw"}


def test_single_channel_at_full_weight():
    out = retarget(frames([{"EyeBlink_L": 1.0}]))
    # side swap: FaceShift _L drives MHX _R; 0.25 → log_3.5(1.25) = 0.17812
    assert nonzero(out) == pytest.approx({"PUpLid_R.z": log35(0.25)}, abs=1e-7)
    assert log35(0.25) == pytest.approx(0.178121, abs=1e-6)


def test_two_channels_summing_past_the_limit():
    out = retarget(frames([{"MouthSmile_L": 1.0, "MouthLeft": 1.0}]))
    # PUpLip_R.z: -0.25 - 0.25 = -0.5 → log → -0.32366 → clamped to -0.25
    assert log35(-0.5) == pytest.approx(-0.323657, abs=1e-6)
    assert out.column("PUpLip_R.z")[0] == pytest.approx(-0.25)
    assert out.column("PMouth_R.z")[0] == pytest.approx(-0.25)
    # PMouth_R.x: -0.085 (smile) - 0.109 (MouthLeft), inside the limits after compression
    assert out.column("PMouth_R.x")[0] == pytest.approx(log35(-0.194), abs=1e-7)
    assert out.column("PMouth_L.x")[0] == pytest.approx(log35(-0.25), abs=1e-7)
    # mouth retraction uses the compressed value *before* the limit clamp
    assert out.column("mouth_retraction")[0] == pytest.approx(-1.8 * log35(-0.5) / 2, abs=1e-6)


def test_negative_components_keep_their_sign():
    out = retarget(frames([{"MouthSmile_L": 0.5}]))
    assert out.column("PMouth_R.x")[0] == pytest.approx(log35(-0.0425), abs=1e-7)
    assert out.column("PMouth_R.z")[0] == pytest.approx(log35(-0.125), abs=1e-7)
    assert out.column("PMouth_R.x")[0] < 0


def test_mouth_retraction_formula_and_clamp():
    smile = retarget(frames([{"MouthSmile_L": 1.0, "MouthSmile_R": 1.0}]))
    assert smile.column("mouth_retraction")[0] == pytest.approx(
        -1.8 * (log35(-0.25) + log35(-0.25)) / 2, abs=1e-6
    )
    frown = retarget(frames([{"MouthFrown_L": 1.0}]))  # corner down → negative → clamped to 0
    assert frown.column("PMouth_R.z")[0] == pytest.approx(log35(0.2), abs=1e-7)
    assert frown.column("mouth_retraction")[0] == 0.0
    # without the input clamp, a huge smile drives the property to its upper limit 1
    m = load_mapping("paper").to_dict()
    m["steps"]["input_clamp"]["enabled"] = False
    big = retarget(frames([{"MouthSmile_L": 50.0, "MouthSmile_R": 50.0}]), parse_mapping(m, "t"))
    assert big.column("mouth_retraction")[0] == 1.0


def test_jaw_rotation_from_jaw_left_and_right():
    out = retarget(frames([{"JawLeft": 1.0}, {"JawRight": 0.4}, {"JawLeft": 1.0, "JawRight": 0.4}]))
    np.testing.assert_allclose(out.column("Jaw.rot_z"), [5.0, -2.0, 3.0], atol=1e-6)
    assert not any(k.startswith("P") for k in nonzero(out, 0))  # not in M


def test_head_is_conjugated_by_a_half_turn_about_x():
    from scipy.spatial.transform import Rotation

    q = np.array([0.9, 0.1, 0.2, 0.3])
    q /= np.linalg.norm(q)
    out = retarget(frames([{}], head_rotation=q[None]))
    got = np.array([out.column(f"head.q{c}")[0] for c in "wxyz"])
    np.testing.assert_allclose(got, [q[0], q[1], -q[2], -q[3]], atol=1e-7)
    m = np.diag([1.0, -1.0, -1.0])
    r = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    expect = Rotation.from_matrix(m @ r @ m.T).as_quat()  # x, y, z, w
    expect = np.r_[expect[3], expect[:3]] * np.sign(expect[3])
    np.testing.assert_allclose(got, expect, atol=1e-6)


def test_gaze_from_the_left_eye():
    out = retarget(frames([{}], eyes=np.array([[10.0, 20.0, -5.0, 7.0]])))
    eyes = [out.column(c)[0] for c in ("eye_L.pitch", "eye_L.yaw", "eye_R.pitch", "eye_R.yaw")]
    assert eyes == pytest.approx(
        [10.0, -20.0, 10.0, -20.0]
    )  # Euler(θ, 0, −φ), left eye drives both


def test_untracked_frames_hold_the_last_tracked_pose():
    rows = [
        {"JawOpen": 0.7},
        {"JawOpen": 0.2},
        {"JawOpen": 0.9},
        {"JawOpen": 0.1},
        {"JawOpen": 0.5},
    ]
    out = retarget(frames(rows, tracked=[False, True, False, False, True]))
    jaw = out.column("PJaw.z")
    assert jaw[0] == 0.0  # before any tracked frame: neutral
    assert jaw[2] == jaw[1] == jaw[3] == pytest.approx(log35(0.25 * 0.2), abs=1e-7)
    assert jaw[4] == pytest.approx(log35(0.25 * 0.5), abs=1e-7)
    assert out.column("head.qw")[0] == 1.0
    np.testing.assert_array_equal(out.tracked, [False, True, False, False, True])


def test_live_path_holds_across_calls_and_resets():
    r = Retargeter("paper")
    first = r.process(frames([{"JawOpen": 0.6}]))
    held = r.process(frames([{"JawOpen": 0.0}], tracked=[False]))
    np.testing.assert_array_equal(held.values, first.values)
    r.reset()
    assert not r.process(frames([{"JawOpen": 0.6}], tracked=[False])).values[0, :29].any()


def test_batch_equals_live_on_random_input():
    rng = np.random.default_rng(7)
    n = 400
    weights = rng.random((n, 51))
    weights[rng.random((n, 51)) < 0.6] = 0.0
    tracked = rng.random(n) > 0.2
    head = rng.normal(size=(n, 4))
    head /= np.linalg.norm(head, axis=1, keepdims=True)
    eyes = rng.uniform(-30, 30, (n, 4))
    batch = FrameBatch(
        time=np.arange(n) / 60, weights=weights, schema="faceshift51", tracked=tracked,
        head_rotation=head, eyes=eyes,
    )  # fmt: skip
    whole = retarget(batch).values
    live = Retargeter("paper")
    per_frame = np.concatenate(
        [live.process(batch.select(slice(i, i + 1))).values for i in range(n)]
    )
    np.testing.assert_allclose(per_frame, whole, atol=1e-6)
    chunks = Retargeter("paper")
    chunked = np.concatenate(
        [chunks.process(batch.select(slice(i, i + 37))).values for i in range(0, n, 37)]
    )
    np.testing.assert_allclose(chunked, whole, atol=1e-6)
    assert (np.abs(whole[:, :29]) <= 0.25).all() and whole[:, :29].std() > 0.01


@pytest.mark.parametrize("schema", ["arkit52", "mediapipe52", "livelinkface61"])
def test_other_schemas_give_the_same_controls_as_faceshift(schema):
    rng = np.random.default_rng(3)
    fs = rng.random((50, 51))
    sch = get_schema(schema)
    ark = fs @ conversion_matrix("faceshift51", "arkit52")
    other = ark @ conversion_matrix("arkit52", schema)
    if schema == "livelinkface61":  # angle channels present but zero
        assert other.shape == (50, 61)
    eyes = rng.uniform(-20, 20, (50, 4))
    a = retarget(FrameBatch(time=np.arange(50), weights=fs, schema="faceshift51", eyes=eyes))
    b = retarget(FrameBatch(time=np.arange(50), weights=other, schema=sch, eyes=eyes))
    np.testing.assert_allclose(b.values, a.values, atol=1e-6)
    assert np.abs(a.values[:, :29]).max() > 0.1


def test_faceshift48_rows_fire_on_48_name_input_only():
    out48 = retarget(frames([{"LipsUpperUp": 1.0}], schema="faceshift48"))
    assert out48.column("PUpLipMid.z")[0] == pytest.approx(log35(-0.25), abs=1e-7)
    assert out48.column("PNose.z")[0] == pytest.approx(log35(-0.1), abs=1e-7)
    # On a 51-name stream both sided rows carry the full row: the contribution doubles.
    out51 = retarget(frames([{"LipsUpperUp_L": 1.0, "LipsUpperUp_R": 1.0}]))
    assert out51.column("PNose.z")[0] == pytest.approx(log35(-0.2), abs=1e-7)


def test_offsets_on_locked_axes_have_no_effect():
    m = load_mapping("paper").to_dict()
    m["entries"].append({"source": "JawOpen", "control": "PJaw", "offset": [0.2, 0.3, 0.0]})
    custom = retarget(frames([{"JawOpen": 1.0}]), parse_mapping(m, "t"))
    paper = retarget(frames([{"JawOpen": 1.0}]))
    np.testing.assert_array_equal(custom.values, paper.values)


def test_lower_lip_clamp_is_off_in_the_paper_preset_and_can_be_enabled():
    row = [{"ChinLowerRaise": 1.0}]
    assert retarget(frames(row)).column("PLoLipMid.z")[0] == pytest.approx(log35(-0.25), abs=1e-7)
    m = load_mapping("paper").to_dict()
    m["steps"]["extra_clamps"][0]["enabled"] = True
    assert retarget(frames(row), parse_mapping(m, "t")).column("PLoLipMid.z")[0] == pytest.approx(
        -0.15
    )


def test_steps_can_be_switched_off():
    m = load_mapping("paper").to_dict()
    m["steps"]["log_compression"]["enabled"] = False
    out = retarget(
        frames([{"MouthSmile_L": 1.0, "MouthLeft": 1.0}, {"EyeBlink_L": 0.5}]),
        parse_mapping(m, "t"),
    )
    assert out.column("PUpLip_R.z")[0] == pytest.approx(-0.25)  # -0.5 clamped
    assert out.column("PUpLid_R.z")[1] == pytest.approx(0.125)  # linear
    m["steps"]["limits"]["enabled"] = False
    out = retarget(frames([{"MouthSmile_L": 1.0, "MouthLeft": 1.0}]), parse_mapping(m, "t"))
    assert out.column("PUpLip_R.z")[0] == pytest.approx(-0.5)
    m["steps"]["head"]["enabled"] = False
    m["steps"]["hold_untracked"]["enabled"] = False
    q = np.array([[0.0, 1.0, 0.0, 0.0]])
    out = retarget(
        frames([{"JawOpen": 1.0}], tracked=[False], head_rotation=q), parse_mapping(m, "t")
    )
    assert out.column("head.qw")[0] == 1.0 and out.column("head.qx")[0] == 0.0  # neutral head
    assert out.column("PJaw.z")[0] == pytest.approx(0.25)  # untracked but applied


def test_input_weights_are_clamped_to_the_unit_range():
    out = retarget(frames([{"JawOpen": -1.0}, {"JawOpen": 2.0}]))
    assert out.column("PJaw.z")[0] == 0.0
    assert out.column("PJaw.z")[1] == pytest.approx(log35(0.25), abs=1e-7)


def test_derived_property_is_clamped_even_without_the_limits_step():
    m = load_mapping("paper").to_dict()
    m["steps"]["limits"]["enabled"] = False
    m["steps"]["input_clamp"]["enabled"] = False
    out = retarget(
        frames([{"MouthSmile_L": 50.0, "MouthSmile_R": 50.0}, {"MouthFrown_L": 1.0}]),
        parse_mapping(m, "t"),
    )
    assert out.column("mouth_retraction").tolist() == [1.0, 0.0]
    assert out.column("PMouth_R.z")[0] < -0.25  # the control itself is not clamped


def test_the_brow_range_can_be_doubled_as_the_paper_says():
    # BrowsU_C at 1.0 → PBrows.z −0.18 (the authors' offset) → log → −0.13207 → × 2 → −0.26414,
    # past the limit: clamped to −0.25 (a full raise); BrowsU_L at 0.5 → PBrow_R.z −0.06 →
    # log → −0.04651 → × 2
    row = [{"BrowsU_C": 1.0, "BrowsU_L": 0.5, "EyeBlink_L": 1.0}]
    off = retarget(frames(row))  # the preset's default: the add-on's own arithmetic
    assert off.column("PBrows.z")[0] == pytest.approx(log35(-0.18), abs=1e-7)
    assert off.column("PBrow_R.z")[0] == pytest.approx(log35(-0.06), abs=1e-7)
    m = load_mapping("paper").to_dict()
    assert m["steps"]["range_gain"]["controls"] == ["PBrows", "PBrow_R", "PBrow_L"]
    assert m["steps"]["range_gain"]["gain"] == 2.0
    m["steps"]["range_gain"]["enabled"] = True  # the paper's text
    out = retarget(frames(row), parse_mapping(m, "t"))
    assert out.column("PBrows.z")[0] == pytest.approx(-0.25)
    assert out.column("PBrow_R.z")[0] == pytest.approx(2 * log35(-0.06), abs=1e-7)
    assert out.column("PUpLid_R.z")[0] == pytest.approx(log35(0.25), abs=1e-7)  # not a brow
    # mouth retraction reads the mouth corners, which the brow gain leaves alone
    m["steps"]["range_gain"].update(enabled=True, controls=["PMouth_R", "PMouth_L"], gain=3.0)
    smile = [{"MouthSmile_L": 0.2, "MouthSmile_R": 0.2}]
    both = retarget(frames(smile), parse_mapping(m, "t"))
    assert both.column("PMouth_R.z")[0] == pytest.approx(3 * log35(-0.05), abs=1e-7)
    assert both.column("mouth_retraction")[0] == pytest.approx(-1.8 * 3 * log35(-0.05), abs=1e-6)


@pytest.mark.parametrize(
    "change, where",
    [
        ({"gain": 0}, "steps.range_gain.gain"),
        ({"gain": "2"}, "steps.range_gain.gain"),
        ({"controls": "PBrows"}, "steps.range_gain.controls"),
        ({"controls": [3]}, "steps.range_gain.controls"),
        ({"colour": 1}, "steps.range_gain.colour"),
    ],
)
def test_range_gain_is_validated(change, where):
    from facecast.errors import MappingError

    m = load_mapping("paper").to_dict()
    m["steps"]["range_gain"].update(change)
    with pytest.raises(MappingError) as e:
        parse_mapping(m, "m.json")
    assert where in str(e.value)


def test_range_gain_on_a_control_the_rig_lacks_is_an_error():
    from facecast.errors import MappingError

    m = load_mapping("paper").to_dict()
    m["steps"]["range_gain"].update(enabled=True, controls=["PBrows", "PEars"])
    with pytest.raises(MappingError, match="no control 'PEars'"):
        retarget(frames([{"BrowsU_C": 1.0}]), parse_mapping(m, "t"))
