"""Issue 14 item 1: a phone take's start timecode survives import → bake → every core export
(Live Link Face CSV, glTF extras, JSON); the Blender formats are checked end to end in
``tests/blender/test_phone_to_interchange.py``. Oracle: the CSV's own first Timecode cell."""

import csv
import json

import pytest

from facecast.formats import export_take, import_take
from facecast.pipeline import bake_take
from tests.conftest import ROOT

CSV = ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv"


def test_the_timecode_reaches_every_core_export(tmp_path):
    from facecast.character.assets import AssetsMissing

    with open(CSV, newline="") as fh:
        rows = list(csv.reader(fh))
    first = rows[1][0]
    take = tmp_path / "t.fctake"
    import_take(CSV).save(take)
    baked = bake_take(take)
    assert baked.timecode == {"start": first, "fps": 60.0}
    data = json.loads(export_take(baked, tmp_path / "t.json").read_text())
    assert data["timecode"] == {"start": first, "fps": 60.0}
    with open(export_take(baked, tmp_path / "t.csv"), newline="") as fh:
        back = list(csv.reader(fh))
    assert [r[0] for r in back[1:]] == [r[0] for r in rows[1:]]  # every frame's timecode
    try:
        raw = export_take(baked, tmp_path / "t.glb").read_bytes()
    except AssetsMissing as e:
        pytest.skip(str(e))
    js = json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])
    info = js["scenes"][0]["extras"]["facecast"]
    assert info["timecode"] == first and info["timecode_fps"] == 60.0
    assert info["fps"] == 30.0 and info["mapping"] == baked.curves.meta["mapping"]
