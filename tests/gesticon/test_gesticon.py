"""The Gesticon on real SQLite: round trips, search, files, migrations, concurrent writers."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from facecast.anim.bake import bake
from facecast.anim.insert import insert_curves
from facecast.anim.ops import sampled_table
from facecast.anim.store import curves_from_baked, set_from_curves
from facecast.demo.performance import six_emotions
from facecast.gesticon import Gesticon
from facecast.gesticon.library import MIGRATIONS, GesticonError
from facecast.takes import Take, load_take


def baked_take(n=None, scale=1.0):
    batch, _ = six_emotions()
    if n:
        batch = batch.select(slice(0, n))
    take = Take.from_frames(batch, meta={"performer": "ana"})
    b = bake(take)
    curves = curves_from_baked(b)
    for c in curves.values():
        c.y *= scale
    return take.with_curves(
        set_from_curves(curves, b.fps, {"rig": "mhx-panel", "mapping": "paper"})
    )


@pytest.fixture
def lib(tmp_path):
    return Gesticon(tmp_path / "g.sqlite")


def test_add_get_search_update_remove(lib):
    take = baked_take(120)
    a = lib.add(take, "smile", "emotion", "happiness", ["happy", "short"], notes="first try")
    b = lib.add(take, "frown", "emotion", "sadness", ["sad"], performer="bo", keep_raw=False)
    c = lib.add(take, "hello", "gloss", None, ["greeting"])
    assert [x.id for x in lib.list()] == [a, b, c]
    clip = lib.get(a)
    assert clip.performer == "ana" and clip.tags == ("happy", "short") and clip.fps == 30
    assert clip.duration == pytest.approx(take.curves.x.max() / 30)
    assert [x.name for x in lib.search(emotion="sadness")] == ["frown"]
    assert [x.name for x in lib.search(tag="greeting")] == ["hello"]
    assert [x.name for x in lib.search(text="TRY")] == ["smile"]  # notes, case-insensitive
    assert [x.name for x in lib.search(text="sad")] == ["frown"]  # tags
    assert [x.name for x in lib.search(category="emotion", performer="bo")] == ["frown"]
    got = lib.take(a)
    np.testing.assert_array_equal(got.curves.y, take.curves.y)
    assert len(got) == len(take) and len(lib.take(b)) == 1  # raw stream dropped on request
    lib.update(a, name="big smile", tags=["happy"])
    assert lib.get(a).name == "big smile" and lib.get(a).tags == ("happy",)
    lib.remove(c)
    assert [x.id for x in lib.list()] == [a, b]
    with pytest.raises(GesticonError, match="no clip with id 99"):
        lib.get(99)


def test_clip_files_round_trip(lib, tmp_path):
    take = baked_take(60)
    cid = lib.add(take, "blink", "gesture", tags_=["eyes"])
    path = lib.export_clip(cid, tmp_path / "blink.fcclip")
    other = Gesticon(tmp_path / "other.sqlite")
    new = other.import_clip(path)
    assert other.get(new).name == "blink" and other.get(new).tags == ("eyes",)
    np.testing.assert_array_equal(other.take(new).curves.x, take.curves.x)
    bad = tmp_path / "bad.fcclip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(GesticonError, match="not a readable facecast clip file"):
        other.import_clip(bad)


def test_migrations_are_recorded_once(tmp_path):
    g = Gesticon(tmp_path / "m.sqlite")
    assert g.schema_version() == MIGRATIONS[-1][0]
    assert g.migrate() == []  # nothing pending the second time
    with pytest.raises(GesticonError, match="no such clip library"):
        Gesticon(tmp_path / "missing.sqlite", create=False)


WRITER = """
import sys
from facecast.gesticon import Gesticon
from facecast.takes import load_take
lib = Gesticon(sys.argv[1])
take = load_take(sys.argv[2])
for i in range(int(sys.argv[3])):
    lib.add(take, f"{sys.argv[4]}-{i}", "gesture", tags_=[sys.argv[4]])
"""


def test_two_processes_writing_lose_nothing(tmp_path):
    db = tmp_path / "c.sqlite"
    Gesticon(db)
    src = baked_take(30).save(tmp_path / "t.fctake")
    procs = [
        subprocess.Popen([sys.executable, "-c", WRITER, str(db), str(src), "25", who])
        for who in ("a", "b")
    ]
    for p in procs:
        assert p.wait(timeout=120) == 0
    names = {c.name for c in Gesticon(db).list()}
    assert len(names) == 50 and {f"a-{i}" for i in range(25)} <= names


def test_insert_a_clip_with_continuous_boundaries():
    target = baked_take(300)
    clip = baked_take(90, scale=0.5)
    out = insert_curves(target, clip, at=100, blend=10)
    _cols, before = sampled_table(target)
    _, after = sampled_table(out)
    np.testing.assert_allclose(after[:100], before[:100], atol=1e-6)  # untouched before
    n = len(sampled_table(clip)[1])  # the clip's frames
    np.testing.assert_allclose(after[100 + n :], before[100 + n :], atol=1e-6)  # and after it
    _, clip_s = sampled_table(clip)
    ctrl = slice(2, 2 + 29)  # the face-board controls (rig units)
    step = np.abs(np.diff(after[:, ctrl], axis=0)).max(axis=1)
    natural = max(
        np.abs(np.diff(before[:, ctrl], axis=0)).max(),
        np.abs(np.diff(clip_s[:, ctrl], axis=0)).max(),
    )
    gap = np.abs(before[100 : 100 + n, ctrl] - clip_s[:, ctrl]).max()
    assert step[95 : 105 + n].max() <= natural + gap / 10 + 1e-6  # the crossfade spreads any jump
    np.testing.assert_allclose(after[112 : 100 + n - 12, 2:], clip_s[12 : n - 12, 2:], atol=1e-6)


def test_gesticon_cli(tmp_path):
    db = tmp_path / "cli.sqlite"
    take = baked_take(60).save(tmp_path / "t.fctake")

    def run(*args):
        cmd = [sys.executable, "-m", "facecast", "gesticon", *map(str, args), "--db", db]
        return subprocess.run(cmd, capture_output=True, text=True)

    r = subprocess.run(
        [sys.executable, "-m", "facecast", "gesticon", "list", "--db", db],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1 and "no such clip library" in r.stderr
    assert run("add", take, "--name", "smile", "--category", "emotion", "--emotion", "happiness",
               "--tag", "happy", "--tag", "demo").returncode == 0  # fmt: skip
    r = run("search", "--tag", "demo", "--json")
    assert [c["name"] for c in json.loads(r.stdout)] == ["smile"]
    r = run("show", "1", "--json")
    assert json.loads(r.stdout)["emotion"] == "happiness"
    assert run("export", "1", "-o", tmp_path / "s.fcclip").returncode == 0
    assert run("import", tmp_path / "s.fcclip").returncode == 0
    target = baked_take(200).save(tmp_path / "target.fctake")
    assert run("insert", "1", target, "--frame", "50", "--blend", "4").returncode == 0
    assert load_take(target).curves.meta["inserted"] == {"at": 50, "frames": 30, "blend": 4}
    r = run("add", take, "--name", "x", "--category", "dance")
    assert r.returncode == 1 and "unknown category 'dance'" in r.stderr
    assert run("remove", "2").returncode == 0
    assert len(json.loads(run("list", "--json").stdout)) == 1
    assert Path(db).exists()


def test_default_location_env_config_xdg(tmp_path, monkeypatch):
    from facecast.gesticon.library import default_db_path

    monkeypatch.delenv("FACECAST_GESTICON", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert default_db_path() == tmp_path / "data" / "facecast" / "gesticon.sqlite"
    cfg = tmp_path / "cfg" / "facecast" / "config.toml"
    cfg.parent.mkdir(parents=True)
    cfg.write_text(f'[gesticon]\ndb = "{tmp_path / "lib.sqlite"}"\n')
    assert default_db_path() == tmp_path / "lib.sqlite"
    monkeypatch.setenv("FACECAST_GESTICON", str(tmp_path / "env.sqlite"))
    assert default_db_path() == tmp_path / "env.sqlite"
    monkeypatch.delenv("FACECAST_GESTICON")
    cfg.write_text("[gesticon\n")
    with pytest.raises(GesticonError, match="bad configuration"):
        default_db_path()


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"category": "dance"}, "unknown category 'dance'"),
        ({"name": ""}, "a clip needs a name"),
        ({"name": "   "}, "a clip needs a name"),
        ({"tags": "smile"}, "tags must be a list"),
        ({"tags": ["ok", ""]}, "tags must be a list"),
        ({"emotion": 3}, "emotion must be text"),
        ({"take": b"x"}, "cannot change take"),
    ],
)
def test_update_refuses_what_add_refuses(lib, fields, message):
    """Issue 16: update once took category="dance" and name="" that add rejects; the clip is
    unchanged after a refused update."""
    cid = lib.add(baked_take(120), "smile", "emotion", tags_=["a"])
    before = lib.get(cid).to_dict()
    with pytest.raises(GesticonError, match=message):
        lib.update(cid, **fields)
    assert lib.get(cid).to_dict() == before
    if "take" not in fields:  # add refuses the same
        args = {"name": "x", "category": "other", **fields}
        tags = args.pop("tags", None)
        with pytest.raises(GesticonError, match=message):
            lib.add(baked_take(120), tags_=tags, **args)
