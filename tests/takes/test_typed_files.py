"""Issue 16 item 3: a take's layers and a clip file's fields are typed models; a file that breaks
them is refused with one line naming the file and the field path, and nothing is stored."""

from __future__ import annotations

import json
import zipfile

import pytest

from facecast.anim.ops import baked
from facecast.demo.performance import six_emotions
from facecast.errors import TakeError
from facecast.gesticon import Gesticon
from facecast.gesticon.library import GesticonError
from facecast.takes import Take, load_take
from facecast.takes.curveset import CurveSet


@pytest.fixture(scope="module")
def take() -> Take:
    batch, _ = six_emotions()
    return baked(Take.from_frames(batch.select(slice(0, 90))), fps=30.0)


def _with_layers(take: Take, layers) -> Take:
    cs = take.curves
    return take.with_curves(CurveSet(**{**cs.__dict__, "meta": {**cs.meta, "layers": layers}}))


L = "curves.meta.layers[0]"
GOOD = {"name": "edit", "mute": False, "solo": False, "keys": {"PJaw.z": [[3, 0.1], [9, 0.0]]}}


@pytest.mark.parametrize(
    ("layer", "field", "message"),
    [
        ({**GOOD, "keys": {"PJaw.z": "abc"}}, f"{L}.keys.PJaw.z", "must be a list"),
        ({**GOOD, "keys": {"PJaw.z": [[9, 0.1], [3, 0.0]]}}, f"{L}.keys.PJaw.z",
         "key frames must increase"),
        ({**GOOD, "keys": {"PJaw.z": [[3, float("nan")]]}}, f"{L}.keys.PJaw.z[0][1]", "finite"),
        ({**GOOD, "solo": "yes"}, "curves.meta.layers[0].solo", "true or false"),
        ({**GOOD, "name": ""}, "curves.meta.layers[0].name", "non-empty"),
        ({**GOOD, "colour": "red"}, "curves.meta.layers[0].colour", "unknown field"),
    ],
)  # fmt: skip
def test_a_take_with_broken_layers_is_refused(tmp_path, take, layer, field, message):
    path = tmp_path / "t.fctake"
    _with_layers(take, [layer]).save(path)
    with pytest.raises(TakeError) as e:
        load_take(path)
    text = str(e.value)
    assert str(path) in text and f"column '{field}'" in text and message in text


def test_good_layers_load_as_written(tmp_path, take):
    path = tmp_path / "t.fctake"
    _with_layers(take, [GOOD]).save(path)
    assert load_take(path).curves.meta["layers"] == [GOOD]


def _clip_file(tmp_path, take, **fields) -> str:
    path = tmp_path / "c.fcclip"
    info = {"format": "facecast.clip", "version": 1, "name": "smile", "category": "emotion",
            "tags": ["a"], **fields}  # fmt: skip
    take.save(tmp_path / "inner.fctake")
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("clip.json", json.dumps(info))
        z.write(tmp_path / "inner.fctake", "take.fctake")
    return str(path)


@pytest.mark.parametrize(
    ("fields", "field", "message"),
    [
        ({"name": "  "}, "name", "a clip needs a name"),
        ({"category": "dance"}, "category", "unknown category 'dance'"),
        ({"tags": "smile"}, "tags", "tags must be a list"),
        ({"notes": 5}, "notes", "notes must be text"),
        ({"has_raw": "no"}, "has_raw", "true or false"),
    ],
)
def test_a_clip_file_with_bad_fields_is_refused_and_nothing_stored(
    tmp_path, take, fields, field, message
):
    lib = Gesticon(tmp_path / "g.sqlite")
    path = _clip_file(tmp_path, take, **fields)
    with pytest.raises(GesticonError) as e:
        lib.import_clip(path)
    text = str(e.value)
    assert path in text and f"column '{field}'" in text and message in text
    assert lib.list() == []
    cid = lib.import_clip(_clip_file(tmp_path, take))  # the same file, fixed, goes in
    assert lib.get(cid).name == "smile" and list(lib.get(cid).tags) == ["a"]
