import json
import subprocess
import sys

import pytest

from facecast.errors import MappingError
from facecast.retarget import Retargeter, load_mapping, mapping_ids, parse_mapping
from tests.conftest import ROOT


def test_paper_preset_matches_the_published_figures(testdata):
    figures = json.loads((testdata / "paper-mapping-faceshift-mhx.json").read_text())
    m = load_mapping("paper")
    got = {(e.source, e.control): list(e.offset) for e in m.entries}
    want = {(s, c): v for s, row in figures["mapping"].items() for c, v in row.items()}
    assert got == want
    assert len({e.source for e in m.entries}) == 47
    assert "095a5ea" in m.meta["provenance"] + m.meta["origin"]


def test_paper_preset_is_what_the_build_tool_writes(testdata, tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("bpp", ROOT / "tools/build_paper_preset.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    figures = json.loads((testdata / "paper-mapping-faceshift-mhx.json").read_text())
    shipped = json.loads((ROOT / "src/facecast/retarget/presets/paper.json").read_text())
    assert mod.build(figures) == shipped


def test_round_trip_through_a_file(tmp_path):
    m = load_mapping("paper")
    path = tmp_path / "m.json"
    m.save(path)
    again = load_mapping(path)
    assert again.to_dict() == m.to_dict()
    assert "paper" in mapping_ids()


def _bad(tmp_path, edit):
    data = load_mapping("paper").to_dict()
    edit(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(format="x"), "format"),
        (lambda d: d.update(version=9), "version"),
        (lambda d: d.update(source_schema="kinect"), "source_schema"),
        (lambda d: d["entries"][0].update(source="Nope"), "entries[0].source"),
        (lambda d: d["entries"][1].update(offset=[0, 1]), "entries[1].offset"),
        (lambda d: d["entries"][1].update(offset=[0, "a", 0]), "entries[1].offset"),
        (lambda d: d["steps"].update(wobble={}), "steps.wobble"),
        (lambda d: d["steps"]["log_compression"].update(base=1.0), "steps.log_compression.base"),
        (lambda d: d["steps"]["head"].update(axis_signs=[1, 1]), "steps.head.axis_signs"),
        (lambda d: d["steps"]["gaze"].update(source_eye="both"), "steps.gaze.source_eye"),
        (lambda d: d["steps"]["limits"].update(enabled="yes"), "steps.limits.enabled"),
    ],
)
def test_bad_mapping_files_name_the_field(tmp_path, edit, field):
    path = _bad(tmp_path, edit)
    with pytest.raises(MappingError) as e:
        load_mapping(path)
    # the field, or a value inside it (entries[1].offset[1])
    assert str(path) in str(e.value) and f"'{field}" in str(e.value)


def test_mapping_naming_an_unknown_control_fails_at_compile(tmp_path):
    path = _bad(tmp_path, lambda d: d["entries"][0].update(control="PEar"))
    with pytest.raises(MappingError, match="no control 'PEar'"):
        Retargeter(path).plan("faceshift51")


def test_parse_rejects_non_objects():
    with pytest.raises(MappingError, match="JSON object"):
        parse_mapping([], "x.json")


def test_core_never_imports_bpy():
    code = (
        "import pkgutil, importlib, sys, facecast\n"
        "for m in pkgutil.walk_packages(facecast.__path__, 'facecast.'):\n"
        "    if m.name != 'facecast.__main__': importlib.import_module(m.name)\n"
        "bad = [m for m in ('bpy', 'mathutils', 'bmesh', 'gpu') if m in sys.modules]\n"
        "print(len(list(pkgutil.walk_packages(facecast.__path__))), bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
