"""Issue 14 item 2: edits survive a re-bake and a re-solve, undoably; values are checked against
the control's range; a bad channel name lists the valid ones; local fixes with falloff or a range.

Oracles: the rig file's own ranges (mhx-panel: ±0.25 for the face-board controls), the value
asked for at the keyed frame, and the new capture itself (away from a local fix the result must
equal the bare capture of the re-bake, computed here by an independent ``bake``)."""

import subprocess
import sys

import numpy as np
import pytest

from facecast.anim import edit
from facecast.anim.bake import bake
from facecast.anim.edit import History
from facecast.anim.ops import sampled_table
from facecast.demo.performance import six_emotions
from facecast.errors import TakeError
from facecast.pipeline import bake_take
from facecast.takes import Take, load_take


def value(take, channel, frame):
    cols, table = sampled_table(take)
    return float(table[int(frame), cols.index(channel)])


@pytest.fixture
def take_file(tmp_path):
    batch, _ = six_emotions()
    path = tmp_path / "t.fctake"
    Take.from_frames(batch.select(slice(0, 600))).save(path)
    return path


def test_rebake_and_resolve_keep_the_edit_layers_and_are_undoable(take_file):
    t = bake_take(take_file, mapping="paper")
    t = edit.insert_key(t, "PJaw.z", 60, 0.2)
    t = edit.add_layer(t, "brows")
    t = edit.insert_key(t, "PBrows.z", 90, -0.1, layer="brows")
    t = edit.set_layer_flag(t, "brows", "mute", True)
    History(take_file).apply(t)
    before = load_take(take_file)
    # re-solve with another mapping: the capture changes, the layers stay
    out = bake_take(take_file, mapping="auto")
    assert out.curves.meta["mapping"] == "auto"
    assert [lay["name"] for lay in edit.layers(out)] == ["edit", "brows"]
    assert edit.layers(out)[1]["mute"] is True
    assert edit.layers(out)[0]["keys"] == edit.layers(before)[0]["keys"]
    # the capture is the new mapping's, recomputed here without the code under test's store
    fresh = bake(load_take(take_file), "auto", fps=30.0)
    col = list(fresh.channels).index("PBrows.z")
    assert value(out, "PBrows.z", 90) == pytest.approx(float(fresh.values[90, col]), abs=1e-5)
    # the offset of the edit layer is re-applied over the new capture: the layer's one key
    # shifts the whole channel by the same amount it had
    jaw = list(fresh.channels).index("PJaw.z")
    offset = edit.layers(before)[0]["keys"]["PJaw.z"][0][1]
    assert value(out, "PJaw.z", 60) == pytest.approx(
        float(fresh.values[60, jaw]) + offset, abs=1e-5
    )
    # undo brings back the take as it was before the re-solve, layers and mapping included
    History(take_file).undo()
    back = load_take(take_file)
    assert back.curves.meta["mapping"] == "paper"
    assert value(back, "PJaw.z", 60) == pytest.approx(0.2, abs=1e-6)


def test_rebake_at_another_rate_moves_the_layer_keys(take_file):
    t = edit.insert_key(bake_take(take_file), "PJaw.z", 60, 0.2, falloff=10)
    History(take_file).apply(t)
    out = bake_take(take_file, fps=60.0)
    frames = sorted(k[0] for k in edit.layers(out)[0]["keys"]["PJaw.z"])
    assert frames == [100.0, 120.0, 140.0]  # 50, 60, 70 at 30 fps, now at 60 fps


def test_values_are_checked_against_the_control_range(take_file):
    t = bake_take(take_file)
    with pytest.raises(TakeError, match=r"PJaw\.z = 5 is outside its range -0\.25 to 0\.25"):
        edit.insert_key(t, "PJaw.z", 10, 5.0)
    with pytest.raises(TakeError, match=r"mouth_retraction = -0\.5 is outside its range 0 to 1"):
        edit.insert_key(t, "mouth_retraction", 10, -0.5)
    for bad in (np.nan, np.inf):
        with pytest.raises(TakeError, match=r"PJaw\.z"):
            edit.insert_key(t, "PJaw.z", 10, bad)
    with pytest.raises(TakeError, match="outside its range"):
        edit.set_pose(t, 10, {"PBrows.z": 0.3})
    assert value(edit.insert_key(t, "PJaw.z", 10, 0.25), "PJaw.z", 10) == pytest.approx(0.25)


def test_an_unknown_channel_lists_the_valid_ones(take_file):
    t = bake_take(take_file)
    with pytest.raises(TakeError) as e:
        edit.insert_key(t, "jaw", 10, 0.1)
    msg = str(e.value)
    assert "did you mean" in msg and "PJaw.z" in msg.split("channels:")[0]
    listed = msg.split("channels: ")[1].rstrip(")").split(", ")
    assert listed == list(t.curves.channels)


def test_a_local_fix_leaves_the_rest_of_the_take_alone(take_file):
    t = bake_take(take_file)
    fixed = edit.insert_key(t, "PJaw.z", 100, 0.2, falloff=8)
    assert value(fixed, "PJaw.z", 100) == pytest.approx(0.2, abs=1e-6)
    for f in (0, 50, 91, 92, 108, 109, 200, 299):  # at and beyond the falloff: the capture
        assert value(fixed, "PJaw.z", f) == pytest.approx(value(t, "PJaw.z", f), abs=1e-6)
    inside = [value(fixed, "PJaw.z", f) - value(t, "PJaw.z", f) for f in range(93, 108)]
    assert all(abs(d) > 0 for d in inside)
    # the additive key (no falloff) shifts every frame
    shifted = edit.insert_key(t, "PJaw.z", 100, 0.2)
    d = value(shifted, "PJaw.z", 100) - value(t, "PJaw.z", 100)
    assert value(shifted, "PJaw.z", 0) - value(t, "PJaw.z", 0) == pytest.approx(d, abs=1e-6)
    # a range holds the same change over it and fades over a frame outside
    held = edit.insert_key(t, "PBrows.z", 120, -0.2, until=180)
    d = value(held, "PBrows.z", 120) - value(t, "PBrows.z", 120)
    for f in (120, 150, 180):
        assert value(held, "PBrows.z", f) - value(t, "PBrows.z", f) == pytest.approx(d, abs=1e-6)
    for f in (118, 182):
        assert value(held, "PBrows.z", f) == pytest.approx(value(t, "PBrows.z", f), abs=1e-6)
    with pytest.raises(TakeError, match="--until 100 is before --frame 120"):
        edit.insert_key(t, "PBrows.z", 120, 0.0, until=100)
    with pytest.raises(TakeError, match="--falloff must be a positive number"):
        edit.insert_key(t, "PBrows.z", 120, 0.0, falloff=0)


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True, cwd=cwd
    )


def test_cli_rebake_keeps_edits_and_rejects_out_of_range(take_file, tmp_path):
    assert _cli("bake", take_file, cwd=tmp_path).returncode == 0
    r = _cli("edit", "key-insert", take_file, "--channel", "PJaw.z", "--frame", 30, "--value", 5,
             cwd=tmp_path)  # fmt: skip
    assert r.returncode == 1 and "outside its range -0.25 to 0.25" in r.stderr
    assert "Traceback" not in r.stderr
    r = _cli("edit", "key-insert", take_file, "--channel", "PJaw.z", "--frame", 30, "--value",
             0.1, "--falloff", 5, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    edited = load_take(take_file)
    r = _cli("bake", take_file, "-m", "auto", cwd=tmp_path)
    assert r.returncode == 0 and "edit layers kept: edit" in r.stderr
    rebaked = load_take(take_file)
    assert rebaked.curves.meta["mapping"] == "auto"
    assert edit.layers(rebaked) == edit.layers(edited)
    assert _cli("edit", "undo", take_file, cwd=tmp_path).returncode == 0
    assert load_take(take_file).curves.meta["mapping"] == edited.curves.meta["mapping"]


def test_edit_and_simplify_accept_a_phone_file_and_never_write_over_it(tmp_path):
    """A Live Link Face take CSV given to ``edit`` or ``simplify``: baked in memory with the
    default mapping, the result written beside it as FILE.fctake; the CSV is untouched."""
    import shutil

    from tests.conftest import ROOT

    csv = tmp_path / "phone.csv"
    shutil.copy(ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv", csv)
    before = csv.read_bytes()
    r = _cli("edit", "key-insert", csv, "--channel", "PJaw.z", "--frame", 10, "--value", 0.1,
             cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = tmp_path / "phone.fctake"
    assert csv.read_bytes() == before and value(load_take(out), "PJaw.z", 10) == pytest.approx(0.1)
    assert load_take(out).timecode is not None  # the phone's timecode came along
    r = _cli("simplify", csv, "--max-error", 0.01, cwd=tmp_path)
    assert r.returncode == 1 and "exists" in r.stderr  # phone.fctake is there: never replaced
    r = _cli("simplify", csv, "--max-error", 0.01, "-o", tmp_path / "s.fctake", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert load_take(tmp_path / "s.fctake").curves.meta["made_by"] == "simplify"
    assert csv.read_bytes() == before
