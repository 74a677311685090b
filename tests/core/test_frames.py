import numpy as np
import pytest

from facecast.errors import FrameError
from facecast.frames import FrameBatch


def batch(n=3, **kw):
    return FrameBatch(time=np.arange(n) / 30, weights=np.zeros((n, 52)), schema="arkit52", **kw)


def test_defaults_and_dtypes():
    b = batch()
    assert b.weights.dtype == np.float32 and b.time.dtype == np.float64
    assert b.tracked.all() and b.tracked.dtype == np.bool_
    np.testing.assert_array_equal(b.head_rotation, [[1, 0, 0, 0]] * 3)
    assert b.eyes.shape == (3, 4) and b.head_translation.shape == (3, 3)
    assert b.schema.id == "arkit52" and len(b) == 3


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"weights": np.zeros((3, 51))}, r"weights must have shape \(3, 52\)"),
        ({"tracked": [1, 0]}, r"tracked must have shape \(3\)"),
        ({"head_rotation": np.zeros((3, 3))}, r"head_rotation must have shape \(3, 4\)"),
        ({"weights": np.full((3, 52), "a")}, "weights must hold real numbers"),
        (
            {"eyes": np.array([[0, 0, 0, 0], [0, np.nan, 0, 0], [0, 0, 0, 0]])},
            "eyes has a non-finite value at frame 1",
        ),
        ({"time": [0.0, 0.2, 0.1]}, "time goes backwards at frame 2"),
    ],
)
def test_validation(kw, match):
    args = {"time": np.arange(3) / 30, "weights": np.zeros((3, 52)), "schema": "arkit52"} | kw
    with pytest.raises(FrameError, match=match):
        FrameBatch(**args)


def test_infinite_weight_rejected():
    w = np.zeros((2, 52))
    w[1, 5] = np.inf
    with pytest.raises(FrameError, match="weights has a non-finite value at frame 1"):
        FrameBatch(time=[0, 1], weights=w, schema="arkit52")


def test_select_and_concatenate():
    b = batch(4, tracked=[True, False, True, True])
    part = b.select(slice(1, 3))
    assert len(part) == 2 and not part.tracked[0]
    joined = FrameBatch.concatenate([b.select(slice(0, 2)), b.select(slice(2, 4))])
    np.testing.assert_array_equal(joined.tracked, b.tracked)
    with pytest.raises(FrameError, match="different schemas"):
        FrameBatch.concatenate(
            [b, FrameBatch(time=[1.0], weights=np.zeros((1, 51)), schema="faceshift51")]
        )
