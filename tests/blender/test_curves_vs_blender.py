"""facecast's curves evaluate as Blender's F-curves do (bpy wheel, auto-clamped handles)."""

import numpy as np

from facecast.anim import Curve


def random_curves(rng, n):
    out = []
    for _ in range(n):
        k = int(rng.integers(2, 12))
        x = np.cumsum(rng.uniform(0.3, 8.0, k)).round(3)
        y = rng.normal(0, 1, k).round(4)
        if rng.random() < 0.3:
            y[int(rng.integers(k))] = y[0]  # equal neighbours
        interp = str(rng.choice(["BEZIER", "BEZIER", "LINEAR", "CONSTANT"]))
        frames = np.concatenate([[x[0] - 2, x[-1] + 3], rng.uniform(x[0], x[-1], 25), x])
        out.append({"x": x.tolist(), "y": y.tolist(), "interp": interp, "frames": frames.tolist()})
    return out


def test_handles_and_values_match_blender(blender):
    rng = np.random.default_rng(2015)
    specs = random_curves(rng, 60)
    got = blender("blender_eval.py", {"curves": specs})
    assert got["version"][0] >= 4
    for spec, ref in zip(specs, got["curves"], strict=True):
        kind = {"BEZIER": 2, "LINEAR": 1, "CONSTANT": 0}[spec["interp"]]
        c = Curve(spec["x"], spec["y"], np.full(len(spec["x"]), kind))
        np.testing.assert_allclose(c.left, ref["left"], atol=2e-5, rtol=1e-5)
        np.testing.assert_allclose(c.right, ref["right"], atol=2e-5, rtol=1e-5)
        np.testing.assert_allclose(c.evaluate(spec["frames"]), ref["values"], atol=5e-5, rtol=1e-5)
