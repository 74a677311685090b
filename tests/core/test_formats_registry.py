"""Issue 16 item 1: one module per file format, each registering its reader and writer; the docs'
table and the export command's formats come from that registry, not from lists typed again."""

from __future__ import annotations

import importlib
import re

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.errors import FacecastError, InputFileError
from facecast.formats import EXPORTERS, FORMATS, export_take, format_table, import_take, read_frames
from facecast.frames import FrameBatch
from facecast.takes import Take
from tests.conftest import ROOT

FORMATS_DIR = ROOT / "src" / "facecast" / "formats"


def test_every_format_module_registers_itself():
    modules = sorted(p.stem for p in FORMATS_DIR.glob("*.py") if p.stem not in ("__init__", "base"))
    for name in modules:
        module = importlib.import_module(f"facecast.formats.{name}")
        assert module.FORMATS, name
        for f in module.FORMATS:
            assert FORMATS[f.name] is f, f"{name}: {f.name} is not in the registry"
    # each format is in exactly one module
    assert len(FORMATS) == sum(
        len(importlib.import_module(f"facecast.formats.{m}").FORMATS) for m in modules
    )


def test_the_docs_table_is_the_registry():
    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- formats:begin -->\n(.*?)\n<!-- formats:end -->", text, re.S)
    assert block, "docs/formats.md has no generated formats table"
    assert block[1] == format_table()


def test_export_writes_every_registered_writer_and_nothing_else():
    writers = {s for f in FORMATS.values() if f.write for s in f.suffixes}
    assert set(EXPORTERS) == writers
    assert {".glb", ".csv", ".bvh", ".json", ".fbx", ".usd", ".fsb"} <= writers
    # every format is read or written by something
    assert all((f.read or f.read_table) or (f.write or f.writes) for f in FORMATS.values())


def test_an_unknown_ending_names_the_known_ones(tmp_path):
    with pytest.raises(FacecastError) as e:
        export_take(Take.from_frames(_frames()), tmp_path / "x.mov")
    assert ".glb" in str(e.value) and ".fsb" in str(e.value)


def _frames(n=25) -> FrameBatch:
    schema = get_schema("faceshift51")
    rng = np.random.default_rng(3)
    t = np.arange(n) / 30.0
    angle = np.linspace(0.0, 0.4, n)
    head = np.column_stack([np.cos(angle / 2), np.zeros(n), np.sin(angle / 2), np.zeros(n)])
    return FrameBatch(
        time=t,
        weights=rng.uniform(0, 1, (n, len(schema))).astype(np.float32),
        schema=schema,
        tracked=np.arange(n) % 7 != 3,
        head_rotation=head,
        head_translation=rng.uniform(-5, 5, (n, 3)),
        eyes=rng.uniform(-20, 20, (n, 4)),
    )


def test_fsb_round_trip(tmp_path):
    """A take in FaceShift's own schema goes to .fsb and comes back as it was (float32 values,
    millisecond time stamps), read both by ending and through import_take."""
    frames = _frames()
    path = export_take(Take.from_frames(frames), tmp_path / "take.fsb")
    back = read_frames(path)
    assert back.schema.id == "faceshift51" and len(back) == len(frames)
    np.testing.assert_allclose(back.time, frames.time, atol=1e-6)
    np.testing.assert_array_equal(back.weights, frames.weights)
    np.testing.assert_array_equal(back.tracked, frames.tracked)
    np.testing.assert_allclose(back.head_rotation, frames.head_rotation, atol=1e-6)
    np.testing.assert_allclose(back.head_translation, frames.head_translation, atol=1e-5)
    np.testing.assert_allclose(back.eyes, frames.eyes, atol=1e-5)
    assert import_take(path).meta["imported_from"]["format"] == "faceshift-fsb"


def test_a_truncated_fsb_is_one_error_naming_the_file(tmp_path):
    path = export_take(Take.from_frames(_frames()), tmp_path / "take.fsb")
    path.write_bytes(path.read_bytes()[:-7])
    with pytest.raises(InputFileError) as e:
        read_frames(path)
    assert e.value.file == str(path) and "ends inside a message" in str(e.value)


def test_the_cli_lists_the_registry(tmp_path):
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "facecast", "take", "formats", "--json"],
                       capture_output=True, text=True, cwd=tmp_path, check=True)  # fmt: skip
    listed = {f["name"]: f for f in json.loads(r.stdout)["formats"]}
    assert list(listed) == list(FORMATS)
    assert listed["faceshift-fsb"]["endings"] == [".fsb"] and listed["faceshift-fsb"]["export"]
    assert not listed["rig-csv"]["read"] and listed["generic-csv"]["read"]
