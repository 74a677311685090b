"""bake → simplify → export --sampled on a take, through the CLI; the take keeps its raw stream."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from facecast.anim.ops import sampled_table
from facecast.demo.performance import six_emotions
from facecast.takes import Take, load_take


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True
    )


@pytest.fixture
def take(tmp_path):
    batch, _ = six_emotions()
    return Take.from_frames(batch, meta={"performer": "t"}).save(tmp_path / "t.fctake")


def test_bake_simplify_export(tmp_path, take):
    r = run("bake", take, "--fps", 30)
    assert r.returncode == 0, r.stderr
    baked = load_take(take)
    assert baked.curves is not None and baked.curves.fps == 30 and len(baked.curves.channels) == 39
    assert len(baked) == 817 and baked.meta == {"performer": "t"}  # the raw stream is untouched
    before = baked.curves.keys
    r = run("simplify", take, "--max-error", 0.001, "-o", tmp_path / "s.fctake")
    assert r.returncode == 0 and f"keys {before} ->" in r.stderr and "<= 0.001" in r.stderr
    simple = load_take(tmp_path / "s.fctake")
    assert simple.curves.keys < before / 10
    _, a = sampled_table(baked)
    _, b = sampled_table(simple)
    assert np.abs(a[:, 2:] - b[:, 2:]).max() <= 0.001 + 1e-6
    r = run("export", tmp_path / "s.fctake", "-o", tmp_path / "c.csv", "--sampled", "--fps", 60)
    assert r.returncode == 0
    rows = list(csv.reader((tmp_path / "c.csv").open()))
    assert rows[0][:3] == ["frame", "time", "PBrows.x"] and len(rows) == 1 + 2 * 408 + 1
    assert load_take(take).curves.keys == before  # -o leaves the input alone


def test_filter_and_errors(tmp_path, take):
    r = run("bake", take, "--filter", "one-euro", "-o", tmp_path / "f.fctake")
    assert (
        r.returncode == 0 and load_take(tmp_path / "f.fctake").curves.meta["filter"]["beta"] == 0.7
    )
    for args, expect in (
        (["bake", take, "--filter", "kalman"], "unknown filter 'kalman'"),
        (["simplify", take, "--max-error", "0.01"], "no curves yet: run facecast bake first"),
        (["simplify", take, "--max-error", "0"], "--max-error must be a positive number"),
        (["export", take, "-o", tmp_path / "x.csv", "--raw", "--sampled"], "not both"),
        (["bake", tmp_path / "none.fctake"], "no such take"),
    ):
        r = run(*args)
        assert r.returncode == 1 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert load_take(take).curves is None  # failed commands changed nothing
