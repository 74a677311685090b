"""The character in Blender: built from the CC0 data, driven by a take recorded over loopback;
what Blender evaluates is what the core computes; the scene survives a save and reopen; a long
take goes into the action in bulk (Blender 4.2, 4.5 and 5.0)."""

import numpy as np
import pytest

from facecast.anim.edit import combined_curves
from facecast.demo.performance import six_emotions
from facecast.demo.run import stream_and_record
from facecast.pipeline import bake_take, simplify_take
from facecast.takes import load_take

# its module fixtures are costly (Blender runs): one xdist worker runs the whole file (make test)
pytestmark = pytest.mark.xdist_group("blender-character")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The six-emotion performance streamed as Live Link Face over loopback, recorded, baked
    with the paper mapping and simplified (Bézier keys with fitted handles)."""
    pytest.importorskip("facecast.character")
    from facecast.character import FaceModel
    from facecast.character.assets import AssetsMissing

    try:
        model = FaceModel.load()
    except AssetsMissing as e:  # the MakeHuman data is installed by make; skip cleanly without it
        pytest.skip(str(e))
    folder = tmp_path_factory.mktemp("recorded")
    batch, _ = six_emotions()
    take, _ = stream_and_record(batch, folder / "take.fctake", speed=8.0)
    bake_take(take, 30.0, "paper")
    simplify_take(take, 0.002)
    return take, model


def _core_shape_values(take_path, model, frames):
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    rig = load_rig("mhx-panel")
    curves = combined_curves(load_take(take_path))
    values = np.tile(rig.neutral.astype(np.float32), (len(frames), 1))
    for j, c in enumerate(rig.channels):
        if c in curves:
            values[:, j] = curves[c].evaluate(np.asarray(frames, float))
    desc = character_scene(model, rig)
    return desc.shapes, desc.shape_weights(values)


def _assert_matches(got, want, version):
    got = np.asarray(got)
    diff = np.abs(got - want)
    if version.startswith("5."):
        # Blender 5.0 writes driver results below 1e-4 as 0 (measured: a driver "a" on a
        # property of 5e-5 gives 0, of 2e-4 gives 2e-4; 4.5 passes both through)
        snapped = (got == 0) & (want < 1e-4)
        diff = np.where(snapped, 0.0, diff)
    assert diff.max() <= 1e-5, f"largest difference {diff.max():.3g}"


def test_recorded_take_drives_the_face_board_as_the_core_computes(blender, recorded, tmp_path):
    take, model = recorded
    frames = list(range(0, 400, 9))
    out = blender(
        "blender_character.py",
        {"take": str(take), "frames": frames, "blend": str(tmp_path / "scene.blend")},
    )
    shapes, want = _core_shape_values(take, model, frames)
    assert out["shape_names"] == list(shapes)
    assert want.max() > 0.5  # the take moves the face
    _assert_matches(out["values"], want, blender.version)
    # the neck weights, set in bulk (one call per distinct weight), are the core's exactly
    assert out["head_weights"]["neck"] == 0.0 and out["head_weights"]["root"] < 1e-7  # float32
    # the face board's convention: local +x is the character's left, local +z is down
    assert np.allclose(out["board"]["x_axis"], [1, 0, 0], atol=1e-6)
    assert np.allclose(out["board"]["z_axis"], [0, 0, -1], atol=1e-6)
    # saved and reopened: the capture action (on its NLA track) and the edit action are intact
    assert out["before"]["fcurves"] >= 30 and out["before"]["tracks"] == 1
    assert out["reopened"]["fcurves"] == out["before"]["fcurves"]
    assert out["reopened"]["tracks"] == 1 and out["reopened"]["edit_action"].endswith(" edit")
    _assert_matches(out["reopened"]["values"], want, blender.version)
    # a key set by hand lands on the edit layer as an offset to the capture (blend Combine): the
    # board shows what was posed, the edit action holds the difference, the capture is untouched
    e = out["edit_layer"]
    assert e["edited_z"] == pytest.approx(e["capture_z"] + 0.05, abs=1e-6)
    assert e["stored_offset_z"] == pytest.approx(0.05, abs=1e-6)
    assert np.allclose(e["edited_quat"], [1, 0, 0, 0], atol=1e-5)  # the head posed straight
    assert not np.allclose(e["capture_quat"], [1, 0, 0, 0], atol=1e-3)  # the capture turns it
    assert e["capture_keys_unchanged"]


def test_a_ten_minute_take_goes_into_the_action_in_bulk(blender):
    out = blender("blender_bulk.py", {"minutes": 10, "fps": 60, "insert_frames": 0})
    assert out["frames"] == 36000 and out["keys"] == 36000 * out["channels"]
    assert out["check_max_diff"] < 1e-6
