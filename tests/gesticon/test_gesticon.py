"""The Gesticon on real SQLite and a real PostgreSQL server (the ``lib`` tests run on both):
round trips, search, files, migrations, keys, the integrity check, concurrent writers."""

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
def lib(db_url):
    return Gesticon(db_url)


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


def test_search_takes_percent_and_underscore_literally(lib):
    """``%`` and ``_`` are LIKE's wildcards: unescaped, "100%" would find "100 frames" and "a_b"
    would find "axb" (the oracle: Python's own substring test over every clip)."""
    take = baked_take(30)
    names = ["100%", "100 frames", "a_b", "axb", "50%_off", "50x off", "back\\slash"]
    for n in names:
        lib.add(take, n, tags_=[n.replace(" ", "-")], notes=f"note {n}")
    for query in ["100%", "%", "_", "a_b", "%_", "\\", "A_B", "x"]:
        got = [c.name for c in lib.search(text=query)]
        want = [n for n in names if query.lower() in n.lower()]
        assert got == want, query


def test_tags_come_back_in_one_order_on_every_backend(lib):
    """A clip's tags in alphabetical order, whatever order they were given in (PostgreSQL keeps
    no insertion order: after a server crash its rows came back in another, issue 17)."""
    a = lib.add(baked_take(30), "x", tags_=["zeta", "alpha", "mu"])
    assert lib.get(a).tags == ("alpha", "mu", "zeta")
    lib.update(a, tags=["b", "a"])
    assert lib.list()[0].tags == ("a", "b") and lib.search(tag="b")[0].tags == ("a", "b")


def test_a_key_stores_a_clip_once(lib):
    take = baked_take(30)
    a = lib.add(take, "smile", tags_=["x"], key="take-7/smile")
    b = lib.add(take, "smile again", tags_=["y"], key="take-7/smile")  # the same key: a no-op
    c = lib.add(take, "smile")  # no key: a new clip every time
    d = lib.add(take, "smile")
    assert a == b and len({a, c, d}) == 3
    assert [(x.name, x.tags) for x in lib.list()] == [("smile", ("x",)), ("smile", ()),
                                                      ("smile", ())]  # fmt: skip
    assert lib.get(a).clip_key == "take-7/smile" and len(lib.get(c).clip_key) == 32
    with pytest.raises(GesticonError, match="a clip key is 1 to 64 characters"):
        lib.add(take, "x", key="k" * 65)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"name": "n" * 201}, "name is longer than 200 characters"),
        ({"tags_": ["t" * 101]}, "tag is longer than 100 characters"),
        ({"name": "a\x00b"}, "name contains a NUL character"),
        ({"notes": "x\x00"}, "notes contains a NUL character"),
        ({"emotion": "e" * 41}, "emotion is longer than 40 characters"),
    ],
)
def test_both_backends_refuse_the_same_text(lib, fields, message):
    """PostgreSQL enforces the column sizes and refuses NUL in text, SQLite neither: the
    library checks both first, so the two refuse the same clips with the same line."""
    args = {"name": "x", **fields}
    with pytest.raises(GesticonError, match=message):
        lib.add(baked_take(30), **args)
    assert lib.list() == []


def test_integrity_finds_what_is_broken(lib):
    from sqlalchemy import insert, update

    from facecast.gesticon.library import clips, tags

    take = baked_take(60)
    a = lib.add(take, "a", tags_=["x"])
    b = lib.add(take, "b")
    c = lib.add(take, "c", keep_raw=False)
    assert lib.integrity() == []
    with lib.engine.begin() as conn:
        conn.execute(insert(tags).values(clip_id=a, tag="x"))  # a second "x" on a
        conn.execute(update(clips).where(clips.c.id == b).values(take=b"not a take"))
        conn.execute(update(clips).where(clips.c.id == c).values(has_raw=1, fps=25.0))
    problems = lib.integrity()
    assert f"clip {a} has the tag 'x' 2 times" in problems
    assert any(p.startswith(f"clip {b}: its take cannot be read") for p in problems)
    assert f"clip {c}: fps or duration differ from its take" in problems
    assert f"clip {c}: has_raw differs from its take" in problems
    assert len(problems) == 4
    assert len(lib.integrity(takes=False)) == 1  # only the tag without reading the takes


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


def test_migrations_are_recorded_once(db_url, tmp_path):
    g = Gesticon(db_url)
    assert g.schema_version() == MIGRATIONS[-1][0] == 3
    assert g.migrate() == []  # nothing pending the second time
    with pytest.raises(GesticonError, match="no such clip library"):
        Gesticon(tmp_path / "missing.sqlite", create=False)


def test_a_library_of_schema_2_gains_the_key_and_keeps_its_clips(tmp_path):
    """A library written before migration 3 (made here by hand with the version-2 schema:
    no clip_key column) opens, is migrated, and its clips stay readable and keyless."""
    import sqlite3

    db = tmp_path / "old.sqlite"
    Gesticon(db).add(baked_take(30), "old", tags_=["kept"])
    con = sqlite3.connect(db)
    con.executescript(
        "DROP INDEX ux_clips_key; ALTER TABLE clips DROP COLUMN clip_key;"
        "DELETE FROM gesticon_migrations WHERE version = 3;"
    )
    con.close()
    g = Gesticon(db)
    assert g.schema_version() == 3
    assert [(c.name, c.tags, c.clip_key) for c in g.list()] == [("old", ("kept",), None)]
    assert g.add(baked_take(30), "new", key="k") == g.add(baked_take(30), "new", key="k")
    assert g.integrity() == []
    con = sqlite3.connect(db)
    assert "ux_clips_key" in {r[1] for r in con.execute("PRAGMA index_list(clips)")}
    con.close()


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
    r = run("check", "--json")
    assert r.returncode == 0 and json.loads(r.stdout) == {"clips": 1, "problems": []}
    import sqlite3

    con = sqlite3.connect(db)
    con.execute("UPDATE clips SET take = x'00'")
    con.commit()
    con.close()
    r = run("check")
    assert r.returncode == 1 and r.stderr.startswith("clip 1: its take cannot be read")
    assert r.stdout == "" and "1 clip(s), 1 problem(s)" in r.stderr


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
