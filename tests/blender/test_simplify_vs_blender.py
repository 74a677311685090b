"""facecast's simplifier against Blender's decimate (ERROR mode), at Blender's measured error."""

import numpy as np

from facecast.anim.bake import bake
from facecast.anim.simplify import simplify_samples
from facecast.demo.performance import six_emotions
from facecast.takes import Take


def test_fewer_keys_than_blender_at_equal_error(blender):
    batch, _ = six_emotions()
    baked = bake(Take.from_frames(batch), fps=30)
    live = [i for i in range(29) if np.ptp(baked.values[:, i]) > 0]
    vals = baked.values[:, live].astype(float)
    names = [baked.channels[i] for i in live]
    ref = blender(
        "blender_decimate.py",
        {"frames": baked.frames.tolist(), "values": vals.T.tolist(), "error": 0.002},
    )
    blender_error = dict(zip(names, ref["max_error"], strict=True))
    ours = simplify_samples(baked.frames, vals, names, blender_error)
    for n in names:
        assert ours.max_error[n] <= blender_error[n] + 1e-9
    assert ours.keys_after < sum(ref["keys"])
