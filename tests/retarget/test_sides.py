"""Which side of the character a one-sided ARKit channel moves, through each built-in mapping
and the face board, read off the shape weights the board's drivers compute (the Blender drivers'
reference, tested against Blender in tests/blender). ARKit names sides as the performer's own
(Apple: eyeBlinkLeft closes the left eye), and so do the character's ARKit shapes (the direct
render of eyeBlinkLeft is read as eyeBlinkLeft by MediaPipe: README, `eval calibrate`).
`paper` keeps the authors' FaceShift L→R swap and so mirrors the performer (the paper's add-on,
as published); `paper-fit` (the default) and `auto` keep the performer's sides."""

import numpy as np
import pytest

from facecast.anim.ops import sampled_table
from facecast.character.scene import character_scene
from facecast.demo.performance import calibration
from facecast.pipeline import bake_take
from facecast.rig import load_rig
from facecast.takes import Take, load_take
from tests.blender.conftest import require_assets

ONE_SIDED = ("eyeBlinkLeft", "browDownLeft", "mouthSmileLeft", "eyeBlinkRight")


def _driven(tmp_path, mapping):
    from facecast.character.model import FaceModel

    require_assets()
    batch, pulses = calibration(channels=ONE_SIDED)
    raw = tmp_path / "raw.fctake"
    Take.from_frames(batch).save(raw)
    bake_take(raw, 10.0, mapping, output=tmp_path / f"{mapping}.fctake")
    take = load_take(tmp_path / f"{mapping}.fctake")
    rig = load_rig(take.curves.meta["rig"])
    scene = character_scene(FaceModel.load(), rig)
    cols, table = sampled_table(take, 10.0)
    values = np.zeros((len(table), len(rig.channels)), np.float32)
    for j, c in enumerate(rig.channels):
        if c in cols:
            values[:, j] = table[:, cols.index(c)]
    weights = scene.shape_weights(values)
    out = {}
    for p in pulses:
        k = round((p.apex_start + p.apex_end) / 2 * 10.0)
        out[p.channel] = {s: float(weights[k, i]) for i, s in enumerate(scene.shapes)}
    return out


def _other(name):
    return name.replace("Left", "Right") if "Left" in name else name.replace("Right", "Left")


@pytest.mark.parametrize("mapping", ["auto", "paper-fit"])
def test_auto_and_paper_fit_keep_the_performers_sides(tmp_path, mapping):
    for channel, w in _driven(tmp_path, mapping).items():
        assert w[channel] > 0.9 and w[_other(channel)] < 0.05, (channel, w[channel])


def test_the_papers_mapping_mirrors_one_sided_channels(tmp_path):
    for channel, w in _driven(tmp_path, "paper").items():
        assert w[_other(channel)] > 0.5 and w[_other(channel)] > 1.5 * w[channel], (
            channel, w[channel], w[_other(channel)],
        )  # fmt: skip
