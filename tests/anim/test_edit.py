"""Edit operations: keys, poses, punch-in boundaries, layers, undo — library and CLI."""

import subprocess
import sys

import numpy as np
import pytest

from facecast.anim import edit
from facecast.anim.bake import bake
from facecast.anim.ops import sampled_table
from facecast.anim.store import curves_from_baked, set_from_curves
from facecast.demo.performance import six_emotions
from facecast.errors import TakeError
from facecast.takes import Take, load_take


def baked(n=None, scale=1.0):
    batch, _ = six_emotions()
    if n:
        batch = batch.select(slice(0, n))
    take = Take.from_frames(batch)
    b = bake(take)
    curves = curves_from_baked(b)
    for c in curves.values():
        c.y *= scale
    return take.with_curves(set_from_curves(curves, b.fps, {"rig": "mhx-panel"}))


def value(take, channel, frame):
    cols, table = sampled_table(take)
    return table[int(frame), cols.index(channel)]


def test_insert_delete_move_keys_on_a_layer_keep_the_capture():
    t = baked()
    capture = t.curves.y.copy()
    t2 = edit.insert_key(t, "PJaw.z", 100, 0.2)
    assert value(t2, "PJaw.z", 100) == pytest.approx(0.2)
    np.testing.assert_array_equal(t2.curves.y, capture)  # capture untouched
    assert edit.layers(t2)[0]["name"] == "edit"
    t3 = edit.move_key(t2, "PJaw.z", 100, 120)
    assert value(t3, "PJaw.z", 120) == pytest.approx(
        0.2 - value(t, "PJaw.z", 100) + value(t, "PJaw.z", 120)
    )
    t4 = edit.delete_key(t3, "PJaw.z", 120)
    assert value(t4, "PJaw.z", 120) == pytest.approx(value(t, "PJaw.z", 120))
    with pytest.raises(TakeError, match=r"unknown rig channel .PEar\.z."):
        edit.insert_key(t, "PEar.z", 10, 0.1)
    with pytest.raises(TakeError, match="outside the take"):
        edit.insert_key(t, "PJaw.z", 9999, 0.1)
    with pytest.raises(TakeError, match=r"no key of .PJaw\.z. at frame 5"):
        edit.delete_key(t2, "PJaw.z", 5)


def test_pose_full_partial_and_copied():
    t = baked()
    p = edit.set_pose(t, 50, {"PJaw.z": 0.1, "PBrows.z": -0.2}, region="jaw")
    assert value(p, "PJaw.z", 50) == pytest.approx(0.1)
    assert value(p, "PBrows.z", 50) == pytest.approx(value(t, "PBrows.z", 50))  # outside the region
    c = edit.set_pose(t, 300, region="mouth", from_frame=40)
    for ch in ("PMouth_L.z", "PMouth_R.x"):
        assert value(c, ch, 300) == pytest.approx(value(t, ch, 40), abs=1e-6)
    with pytest.raises(TakeError, match="unknown region"):
        edit.set_pose(t, 10, region="ears", from_frame=1)


def test_punch_in_is_continuous_at_both_ends_and_per_region():
    t = baked()
    new = baked(scale=0.3)
    p = edit.punch_in(t, new, 120, 200, region="mouth", blend=8, source_offset=120)
    cols, a = sampled_table(t)
    _, b = sampled_table(p)
    _, n = sampled_table(new)
    mouth = [cols.index(c) for c in edit.region_channels(t.curves.channels, "mouth")]
    brows = [cols.index(c) for c in edit.region_channels(t.curves.channels, "brows")]
    np.testing.assert_allclose(b[:, brows], a[:, brows], atol=1e-6)  # other regions untouched
    np.testing.assert_allclose(b[130:190][:, mouth], n[130:190][:, mouth], atol=1e-6)
    np.testing.assert_allclose(b[:120][:, mouth], a[:120][:, mouth], atol=1e-6)
    np.testing.assert_allclose(b[201:][:, mouth], a[201:][:, mouth], atol=1e-6)
    for edge in (120, 200):  # continuity: steps at the boundaries no larger than nearby motion
        step = np.abs(np.diff(b[edge - 10 : edge + 10][:, mouth], axis=0)).max()
        gap = np.abs(a[edge][mouth] - n[edge][mouth]).max()
        assert step <= np.abs(np.diff(a[:, mouth], axis=0)).max() + gap / 8 + 1e-6
    with pytest.raises(TakeError, match="outside the take"):
        edit.punch_in(t, new, 300, 5000)


def test_layers_mute_solo_bake_down():
    t = baked()
    base = value(t, "PJaw.z", 60)
    t = edit.add_layer(t, "a")
    t = edit.insert_key(t, "PJaw.z", 60, base + 0.05, layer="a")
    t = edit.add_layer(t, "b")
    t = edit.insert_key(t, "PJaw.z", 60, base + 0.08, layer="b")  # b adds 0.03 on top of a
    assert value(t, "PJaw.z", 60) == pytest.approx(base + 0.08)
    muted = edit.set_layer_flag(t, "b", "mute", True)
    assert value(muted, "PJaw.z", 60) == pytest.approx(base + 0.05)
    solo = edit.set_layer_flag(t, "b", "solo", True)
    assert value(solo, "PJaw.z", 60) == pytest.approx(base + 0.03)
    down = edit.bake_down(t)
    assert edit.layers(down) == [] and value(down, "PJaw.z", 60) == pytest.approx(base + 0.08)
    with pytest.raises(TakeError, match="exists"):
        edit.add_layer(t, "a")


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "facecast", "edit", *map(str, args)], capture_output=True, text=True
    )


def test_cli_edits_undo_redo(tmp_path):
    path = baked().save(tmp_path / "t.fctake")
    original = path.read_bytes()
    assert (
        run("key-insert", path, "--channel", "PJaw.z", "--frame", 40, "--value", 0.2).returncode
        == 0
    )
    assert value(load_take(path), "PJaw.z", 40) == pytest.approx(0.2)
    assert run("pose", path, "--frame", 60, "--set", "PBrows.z=-0.1").returncode == 0
    assert run("undo", path).returncode == 0
    assert run("undo", path).returncode == 0
    assert path.read_bytes() == original
    assert run("redo", path).returncode == 0
    assert value(load_take(path), "PJaw.z", 40) == pytest.approx(0.2)
    src = baked(scale=0.5).save(tmp_path / "new.fctake")
    assert (
        run(
            "punch-in", path, "--from", src, "--start", 10, "--end", 50, "--region", "jaw"
        ).returncode
        == 0
    )
    assert run("layer-add", path, "extra").returncode == 0
    assert run("layer-mute", path, "edit").returncode == 0
    assert run("bake-down", path).returncode == 0
    before = path.read_bytes()
    for args, expect in (
        (
            ["key-insert", path, "--channel", "Nope.z", "--frame", 1, "--value", 0],
            "unknown rig channel 'Nope.z'",
        ),
        (["punch-in", path, "--from", src, "--start", 300, "--end", 9000], "outside the take"),
        (["pose", path, "--frame", 1, "--set", "PJaw.z"], "--set takes CHANNEL=VALUE"),
        (
            [
                "key-insert",
                tmp_path / "bad.fctake",
                "--channel",
                "PJaw.z",
                "--frame",
                1,
                "--value",
                0,
            ],
            "no such take",
        ),
    ):
        r = run(*args)
        assert r.returncode == 1 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert path.read_bytes() == before  # failed edits leave the take unchanged
    corrupt = tmp_path / "corrupt.fctake"
    corrupt.write_bytes(b"PK\x03\x04broken")
    r = run("bake-down", corrupt)
    assert r.returncode == 1 and "not a readable take file" in r.stderr
    r = run("redo", path)
    assert r.returncode == 1 and "nothing to redo" in r.stderr


def test_a_pose_evaluates_the_take_once_not_once_per_channel(monkeypatch):
    """Issue 16 item 7: keying a 29-channel pose reads the capture once (it re-evaluated the
    whole take once per channel, about 0.7 s); the values are still exact."""
    t = edit.insert_key(baked(), "PJaw.z", 100, 0.1)
    pose = {c: 0.05 for c in t.curves.channels if c.startswith(("P", "mouth_"))}
    calls = []
    real = edit.curves_from_set
    monkeypatch.setattr(edit, "curves_from_set", lambda cs: calls.append(1) or real(cs))
    p = edit.set_pose(t, 200, pose)
    assert len(calls) == 1
    monkeypatch.undo()
    for c in pose:
        assert value(p, c, 200) == pytest.approx(0.05, abs=1e-6), c
