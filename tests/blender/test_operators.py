"""The extension's operators end to end, headless, on Blender 4.5 and 5.0: the animator's path
from building the character to a rendered video, with a real tracker stream on loopback."""

import pytest

# its module fixtures are costly (Blender runs): one xdist worker runs the whole file (make test)
pytestmark = pytest.mark.xdist_group("blender-operators")


@pytest.fixture(scope="module")
def assets():
    from facecast.character import load_assets
    from facecast.character.assets import AssetsMissing

    try:
        load_assets()
    except AssetsMissing as e:  # installed by make; skip cleanly without the data (only that)
        pytest.skip(str(e))


def test_capture_edit_store_and_render_through_the_operators(blender, assets, tmp_path):
    out = blender("blender_operators.py", {"dir": str(tmp_path)})
    assert out["built"]["shape_keys"] == 40  # Basis + the 39 shapes the panel drives
    assert out["preview"]["status"] == "live" and out["preview"]["moved"] > 0.01
    # every frame of the 817-frame performance recorded, baked at 30 fps and put on the board
    assert out["recorded_frames"] == 817 and out["take"]["frames"] == 817
    # while recording (before Stop), every 0.25 s: the counter and the preview advance
    during = out["during_recording"]
    counts = [d["recorded"] for d in during]
    assert len(during) >= 4 and all(d["status"] == "recording" for d in during)
    assert counts == sorted(counts) and counts[0] < counts[-1] <= 817
    assert len(set(counts)) >= 3 and 0 < counts[len(counts) // 2] < 817
    assert len({tuple(d["pose"]) for d in during}) >= 3  # the face board moves meanwhile
    assert during[-1]["label"].startswith(f"{counts[-1]} frames, ")
    assert out["take"]["capture_fcurves"] == 39 and out["take"]["blend_type"] == "COMBINE"
    assert out["take"]["edit_action"].endswith(" edit") and out["take"]["frame_end"] > 300
    assert out["simplified_keys"] < out["take"]["capture_keys"] / 5
    # Simplify called from Python with no argument took the scene's Max error (0.005): its key
    # count is the core's at 0.005, not at the operator's own default 0.002
    sim = out["simplify_scene_setting"]
    assert sim["keys"] == sim["expect"]["0.005"] < sim["expect"]["0.002"]
    assert out["clips"] == ["six emotions"]
    assert out["insert"]["after"] != out["insert"]["before"]
    assert out["row"] and out["row"][0]["control"] == "PJaw" and out["row"][0]["offset"][2] > 0
    changed = out["punch_in"]["changed_frames"]
    assert out["punch_in"]["same_path"] and changed
    assert min(changed) >= 40 - 4 and max(changed) <= 80 + 4  # the range and its blends only
    assert out["punch_in"]["brows_unchanged"]  # region "mouth" only
    # re-solve with another mapping keeps the edit layers, shown apart on the board, undoable
    r = out["resolve"]
    assert r["mapping"] == "auto" and r["layers_same"]
    assert "facecast capture" in r["tracks"] and "facecast layer brows" in r["tracks"]
    assert r["brows_keys"] == 1 and 'pose.bones["PJaw"].location' in r["edit_paths"]
    assert r["jaw_at_50"] == pytest.approx(r["core_jaw_at_50"], abs=1e-4)
    assert r["undone_mapping"] != "auto"
    assert out["render"]["size"] > 1000
    # at the scene's output size (192 x 144 at 50 %), every frame of the range (0-2)
    assert out["render"]["pixels"] == [96, 72] and out["render"]["frames"] == 3
    assert out["built_size"] == [640, 480, 100]  # Build Character's, the command line's default
    # the live panel's allow list refuses other senders, and a receiver failure is shown
    assert out["allow"]["errors"] == 20 and out["allow"]["status"] == "live"
    assert out["failed"]["status"].startswith("failed: socket error")
    assert out["failed"]["session_gone"]
