"""What facecast computes is what Blender shows: baked and simplified curves written through the
extension's bridge (bulk foreach_set) evaluate in Blender as in facecast."""

import numpy as np

from facecast.anim import BEZIER, CONSTANT, LINEAR, Curve
from facecast.anim.bake import bake
from facecast.anim.simplify import simplify_samples
from facecast.demo.performance import six_emotions
from facecast.takes import Take


def test_simplified_and_auto_curves_round_trip_through_blender(blender):
    batch, _ = six_emotions()
    baked = bake(Take.from_frames(batch), fps=30)
    names = [baked.channels[i] for i in range(8)]
    res = simplify_samples(baked.frames, baked.values[:, :8], names, 0.002)
    # handle lengths other than 1/3 of the span (the compiled engine's grid) go through too
    fractions = [(c.right[:-1, 0] - c.x[:-1]) / np.diff(c.x) for c in res.curves.values()]
    assert any((np.abs(f - 1 / 3) > 1e-6).any() for f in fractions)
    frames = np.linspace(0, baked.frames[-1], 300)

    def spec(c, at):
        fields = ("x", "y", "interp", "left", "right", "auto")
        return {**{f: getattr(c, f).tolist() for f in fields}, "frames": at.tolist()}

    auto = Curve([0, 7, 15, 30], [0.0, 0.2, -0.1, 0.05])
    mixed = Curve([0, 5, 12, 20, 30], [0.1, 0.6, 0.2, 0.8, 0.0])
    mixed.interp = np.array([CONSTANT, LINEAR, BEZIER, CONSTANT, LINEAR], np.int8)
    at = np.linspace(-2, 32, 80)
    specs = [spec(res.curves[n], frames) for n in names] + [spec(auto, at), spec(mixed, at)]
    got = blender("blender_bridge.py", {"curves": specs})
    for n, values in zip(names, got["values"], strict=False):
        np.testing.assert_allclose(values, res.curves[n].evaluate(frames), atol=2e-5)
    np.testing.assert_allclose(got["values"][-2], auto.evaluate(at), atol=2e-5)
    np.testing.assert_allclose(got["values"][-1], mixed.evaluate(at), atol=2e-5)
