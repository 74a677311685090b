import numpy as np
import pytest

from facecast.anim import BEZIER, CONSTANT, LINEAR, Curve
from facecast.errors import TakeError


def test_interpolations():
    x, y = [0, 10, 20], [0.0, 1.0, 0.0]
    assert Curve(x, y, [CONSTANT] * 3).evaluate([5, 15]).tolist() == [0.0, 1.0]
    assert Curve(x, y, [LINEAR] * 3).evaluate([5, 15]).tolist() == [0.5, 0.5]
    b = Curve(x, y, [BEZIER] * 3)
    v = b.evaluate(np.linspace(0, 20, 201))
    assert v.max() == pytest.approx(1.0) and v.min() == pytest.approx(0.0)  # clamped: no overshoot
    assert b.evaluate([-5, 0, 10, 20, 30]).tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]


def test_auto_clamped_handles_are_flat_at_extrema_and_ends():
    c = Curve([0, 10, 20, 30], [0.0, 1.0, 0.5, 2.0])
    assert c.left[1, 1] == c.right[1, 1] == 1.0  # extremum
    assert c.left[0, 1] == c.right[0, 1] == 0.0 and c.left[3, 1] == c.right[3, 1] == 2.0
    assert c.left[2, 0] < 20 < c.right[2, 0]


def test_monotonic_keys_never_overshoot():
    rng = np.random.default_rng(0)
    y = np.cumsum(rng.random(30))
    c = Curve(np.arange(30) * 3.0, y)
    v = c.evaluate(np.linspace(0, 87, 2000))
    assert (np.diff(v) >= -1e-9).all()


def test_bad_keys():
    with pytest.raises(TakeError, match="strictly increasing"):
        Curve([0, 1, 1], [0, 0, 0])
    with pytest.raises(TakeError, match="same length"):
        Curve([0, 1], [0])


def test_curves_agree_with_the_bezier_oracle_written_from_the_definition():
    """facecast's evaluator against the tests' own (bisection on x(t), de Casteljau's
    polynomial): the oracle the simplifier's bound is measured with."""
    from tests.anim.bezier_oracle import evaluate

    rng = np.random.default_rng(7)
    x = np.cumsum(rng.uniform(1, 6, 12))
    c = Curve(x, rng.normal(0, 0.2, 12))
    frames = np.linspace(x[0] - 3, x[-1] + 3, 400)
    np.testing.assert_allclose(c.evaluate(frames), evaluate(c, frames), atol=1e-9)
    # a straight line drawn as Béziers (handles at thirds on the line) is the line
    line = Curve(np.array([0.0, 9.0]), np.array([0.0, 3.0]))
    line.left[:] = [[-3.0, -1.0], [6.0, 2.0]]
    line.right[:] = [[3.0, 1.0], [12.0, 4.0]]
    np.testing.assert_allclose(evaluate(line, np.arange(10.0)), np.arange(10.0) / 3, atol=1e-12)
