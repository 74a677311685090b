"""Issue 16 item 2: a small public API from ``facecast`` itself, loaded on first use."""

import importlib
import subprocess
import sys

import pytest

import facecast


def test_every_public_name_is_the_object_where_it_lives():
    for name, module in facecast.PUBLIC.items():
        assert getattr(facecast, name) is getattr(importlib.import_module(module), name), name
    assert set(facecast.PUBLIC) <= set(dir(facecast))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        facecast.nope  # noqa: B018


def test_import_facecast_stays_light():
    heavy = ("scipy", "sqlalchemy", "numpy", "facecast.anim")
    code = f"import sys, facecast; print(sorted(m for m in {heavy!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


def test_the_docstring_example_runs(tmp_path, monkeypatch):
    """The API as the package docstring shows it, without Blender: import a phone file, bake,
    simplify, export."""
    from tests.conftest import ROOT

    monkeypatch.chdir(tmp_path)
    take = facecast.import_take(ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv")
    take.save("take.fctake")
    baked = facecast.bake_take("take.fctake", mapping="paper-fit")
    assert baked.curves.meta["mapping"] == "paper-fit" and baked.timecode is not None
    report = facecast.simplify_take("take.fctake", max_error=0.002)
    assert report.keys_after < report.keys_before
    out = facecast.export_take(facecast.load_take("take.fctake"), "take.json")
    assert out.exists()
