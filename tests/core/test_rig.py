import json

import numpy as np
import pytest

from facecast.errors import RigError
from facecast.rig import load_rig, rig_ids

PAPER_ORDER = [
    "PBrows", "PBrow_R", "PBrow_L", "PUpLid_R", "PUpLid_L", "PLoLid_L", "PLoLid_R", "PNose",
    "PCheek_L", "PCheek_R", "PUpLipMid", "PUpLip_R", "PUpLip_L", "PMouth_R", "PMouth_L",
    "PLoLip_R", "PLoLip_L", "PLoLipMid", "PMouthMid", "PJaw",
]  # fmt: skip


def test_mhx_panel_channels_and_limits():
    assert "mhx-panel" in rig_ids()
    rig = load_rig("mhx-panel")
    assert [c.name for c in rig.controls] == PAPER_ORDER
    two_axis = {c.name for c in rig.controls if list(c.axes) == ["x", "z"]}
    assert two_axis == {
        "PBrows", "PNose", "PCheek_L", "PCheek_R", "PUpLipMid", "PMouth_R", "PMouth_L",
        "PLoLipMid", "PMouthMid",
    }  # fmt: skip
    assert rig.n_control_channels == 29
    assert rig.channels[:3] == ("PBrows.x", "PBrows.z", "PBrow_R.z")
    assert "PJaw.z" in rig.index and "PJaw.x" not in rig.index
    assert rig.channels[29:] == (
        "mouth_retraction", "Jaw.rot_z", "head.qw", "head.qx", "head.qy", "head.qz",
        "eye_L.pitch", "eye_L.yaw", "eye_R.pitch", "eye_R.yaw",
    )  # fmt: skip
    lo, hi = rig.limits
    np.testing.assert_array_equal(lo[:29], -0.25)
    np.testing.assert_array_equal(hi[:29], 0.25)
    assert (lo[29], hi[29]) == (0.0, 1.0)
    assert np.isinf(hi[rig.index["head.qw"]])
    assert rig.neutral[rig.index["head.qw"]] == 1.0 and rig.neutral.sum() == 1.0


def test_control_order_matches_the_paper_figures(testdata):
    figures = json.loads((testdata / "paper-mapping-faceshift-mhx.json").read_text())
    assert [c.name for c in load_rig("mhx-panel").controls] == figures["controllers"]


def _write(tmp_path, data):
    p = tmp_path / "rig.json"
    p.write_text(json.dumps(data))
    return p


BASE = {
    "format": "facecast.rig",
    "version": 1,
    "id": "r",
    "controls": [{"name": "A", "axes": {"z": [-1, 1]}}],
}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"format": "other"}, "format"),
        ({"version": 2}, "version"),
        ({"controls": [{"name": "A", "axes": {"w": [0, 1]}}]}, "controls[0].axes"),
        ({"controls": [{"name": "A", "axes": {"z": [1, -1]}}]}, "controls[0].axes.z"),
        (
            {"properties": [{"name": "p", "min": 0, "max": 1, "default": 2}]},
            "properties[0].default",
        ),
        ({"drivers": [{"channel": "B.z", "shape": "s", "k": 4}]}, "drivers[0].channel"),
        ({"drivers": [{"channel": "A.z", "shape": "s", "k": "4"}]}, "drivers[0].k"),
        ({"controls": 5}, "controls"),  # was a TypeError (exit 2)
        ({"controls": [{"name": "", "axes": {"z": [0, 1]}}]}, "controls[0].name"),
        ({"properties": [{"name": "p", "min": -2, "max": -1}]}, "properties[0].default"),
        ({"bones": [{"name": "b", "channels": {"rz": {"min": True}}}]}, "bones[0].channels.rz.min"),
        (
            {"drivers": [{"channel": "A.z", "shape": "s", "k": 1, "range": [2, 1]}]},
            "drivers[0].range",
        ),
    ],
)
def test_bad_rig_files_name_the_field(tmp_path, change, field):
    path = _write(tmp_path, BASE | change)
    with pytest.raises(RigError) as e:
        load_rig(path)
    assert str(path) in str(e.value) and repr(field) in str(e.value)


def test_drivers_have_room_in_the_format(tmp_path):
    rig = load_rig(
        _write(tmp_path, BASE | {"drivers": [{"channel": "A.z", "shape": "jawOpen", "k": 4.0}]})
    )
    (d,) = rig.drivers
    assert (d.channel, d.shape, d.k, d.min, d.max) == ("A.z", "jawOpen", 4.0, 0.0, 1.0)


def test_missing_and_invalid_rig_files(tmp_path):
    with pytest.raises(RigError, match="no such rig"):
        load_rig(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(RigError, match="not valid JSON"):
        load_rig(bad)
