"""Issue 14 item 3: ``--json`` on the commands that produce a result (one JSON object on stdout,
nothing else there), ``gesticon show`` as a table, ``eval jaccard`` reading the
``report_tables.csv`` that ``eval report`` writes.

Oracles: the files the commands wrote, read back by the library or by the csv module; J computed
here with NumPy from the CSV's own numbers."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from facecast.demo.performance import six_emotions
from facecast.takes import Take, load_take
from tests.conftest import ROOT

CSV = ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv"


def run(*args, cwd):
    r = subprocess.run(
        [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True, cwd=cwd
    )
    assert r.returncode == 0, r.stderr
    return r


def as_json(*args, cwd):
    return json.loads(run(*args, "--json", cwd=cwd).stdout)


def test_json_results_match_the_files_written(tmp_path):
    with open(CSV, newline="") as fh:
        rows = list(csv.reader(fh))
    t = tmp_path / "t.fctake"
    r = as_json("take", "import", CSV, "-o", t, cwd=tmp_path)
    assert r["frames"] == len(rows) - 1 and r["timecode"]["start"] == rows[1][0]
    r = as_json("bake", t, cwd=tmp_path)
    baked = load_take(t)
    assert r["keys"] == baked.curves.keys and r["channels"] == len(baked.curves.channels)
    assert r["mapping"] == baked.curves.meta["mapping"] and r["layers_kept"] == []
    r = as_json("simplify", t, "--max-error", 0.01, cwd=tmp_path)
    assert r["keys_before"] == baked.curves.keys
    assert r["keys_after"] == load_take(t).curves.keys < r["keys_before"]
    assert r["max_error"] <= 0.01
    r = as_json("export", t, "-o", tmp_path / "s.csv", "--sampled", cwd=tmp_path)
    with open(tmp_path / "s.csv", newline="") as fh:
        assert r["frames"] == len(list(csv.reader(fh))) - 1 and r["format"] == "sampled"
    r = as_json("retarget", CSV, "-o", tmp_path / "r.csv", cwd=tmp_path)
    assert r["frames"] == len(rows) - 1
    r = as_json("gesticon", "add", t, "--name", "[/x] clip", "--tag", "a", "--db", "g.db",
                cwd=tmp_path)  # fmt: skip
    assert r["name"] == "[/x] clip" and r["tags"] == ["a"] and r["id"] == 1


def test_gesticon_show_is_a_table_not_reprs(tmp_path):
    batch, _ = six_emotions()
    t = tmp_path / "t.fctake"
    Take.from_frames(batch.select(slice(0, 120))).save(t)
    run("bake", t, cwd=tmp_path)
    run("gesticon", "add", t, "--name", "smile", "--tag", "a", "--tag", "b", "--db", "g.db",
        cwd=tmp_path)  # fmt: skip
    out = run("gesticon", "show", "1", "--db", "g.db", cwd=tmp_path).stdout
    assert "['a', 'b']" not in out and "a, b" in out  # no Python list repr
    assert "│ name" in out and "smile" in out


def test_eval_jaccard_reads_report_tables_csv(tmp_path):
    run("eval", "design", "-o", tmp_path / "design.json", cwd=tmp_path)
    run("eval", "simulate", "-d", tmp_path / "design.json", "-o", tmp_path / "export.csv",
        "--respondents", 20, "--complete", 20, cwd=tmp_path)  # fmt: skip
    run("eval", "report", tmp_path / "export.csv", "-d", tmp_path / "design.json", "-o",
        tmp_path / "report.html", "--resamples", 100, cwd=tmp_path)  # fmt: skip
    tables = tmp_path / "report_tables.csv"
    with open(tables, newline="") as fh:
        rows = list(csv.DictReader(fh))
    types = sorted({r["type"] for r in rows})
    a, b = types[0], types[1]

    def table(kind, emotion):
        sel = [r for r in rows if r["type"] == kind and r["intended"] == emotion]
        rated = list(dict.fromkeys(r["rated"] for r in sel))
        levels = list(dict.fromkeys(r["level"] for r in sel))
        m = {(r["rated"], r["level"]): float(r["normalised"]) for r in sel}
        return np.array([[m[(x, lv)] for lv in levels] for x in rated])

    emotions = list(dict.fromkeys(r["intended"] for r in rows))
    expect = {}
    for e in emotions:
        x, y = table(a, e), table(b, e)
        expect[e] = np.minimum(x, y).sum() / np.maximum(x, y).sum()
    got = as_json("eval", "jaccard", tables, "--types", f"{a},{b}", cwd=tmp_path)
    assert got["types"] == [a, b]
    for e in emotions:
        assert got["per_emotion"][e] == pytest.approx(expect[e], abs=1e-9)
    assert got["mean"] == pytest.approx(np.mean(list(expect.values())), abs=1e-9)
    r = subprocess.run([sys.executable, "-m", "facecast", "eval", "jaccard", str(tables)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 1 and "--types" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "facecast", "eval", "jaccard", str(tables), "--types",
                        f"{a},nope"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 1 and "no rows of type 'nope'" in r.stderr
