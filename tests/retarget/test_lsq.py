"""The NumPy bounded least squares against SciPy's (``lsq_linear``, BVLS and the trust-region
method) and against the optimality conditions themselves; the solver no longer loads SciPy."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from facecast.errors import MappingError
from facecast.retarget.lsq import bounded_lstsq


def _problem(rng, m, n, ridge=0.1):
    a = np.vstack([rng.normal(size=(m, n)), ridge * np.eye(n)])
    b = np.concatenate([rng.normal(size=m) * rng.uniform(0.1, 10), np.zeros(n)])
    lo = np.where(rng.random(n) < 0.7, 0.0, -rng.uniform(0, 2, n))
    return a, b, lo, rng.uniform(0.01, 2, n)


@pytest.mark.parametrize("seed", range(6))
def test_the_optimum_is_scipys(seed):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        n = int(rng.integers(1, 80))
        a, b, lo, hi = _problem(rng, int(rng.integers(n, 300)), n)
        x = bounded_lstsq(a, b, lo, hi)
        for method in ("bvls", "trf"):
            ref = lsq_linear(a, b, bounds=(lo, hi), method=method, tol=1e-12, max_iter=2000).x
            np.testing.assert_allclose(x, ref, atol=1e-6 if method == "trf" else 1e-10)


def test_the_optimality_conditions_hold():
    """KKT: inside the box the gradient is zero; at a lower bound it points up, at an upper one
    down — checked here directly, no other solver involved."""
    rng = np.random.default_rng(42)
    for _ in range(40):
        a, b, lo, hi = _problem(rng, 120, 30)
        x = bounded_lstsq(a, b, lo, hi)
        g = a.T @ (a @ x - b)  # the gradient of ½‖ax − b‖²
        inside = (x > lo + 1e-12) & (x < hi - 1e-12)
        assert np.all((x >= lo) & (x <= hi))
        assert np.abs(g[inside]).max(initial=0) < 1e-8
        assert np.all(g[x <= lo + 1e-12] >= -1e-8) and np.all(g[x >= hi - 1e-12] <= 1e-8)


def test_edge_cases():
    a = np.eye(3)
    # the unconstrained optimum inside the box is returned as it is
    np.testing.assert_allclose(bounded_lstsq(a, [0.5, 0.2, 0.1], 0, 1), [0.5, 0.2, 0.1])
    # equal bounds fix a variable; the others still move
    x = bounded_lstsq(a, [5.0, 5.0, -5.0], [0.3, 0, 0], [0.3, 1, 1])
    np.testing.assert_allclose(x, [0.3, 1.0, 0.0])
    # a wide matrix (fewer rows than unknowns) still gives a point in the box
    x = bounded_lstsq(np.ones((1, 4)), [10.0], 0, 1)
    np.testing.assert_allclose(x, [1, 1, 1, 1])
    with pytest.raises(MappingError, match="lower > upper"):
        bounded_lstsq(a, [1, 2, 3], 1, 0)
    with pytest.raises(MappingError, match="not finite"):
        bounded_lstsq(a, [1, np.nan, 3], 0, 1)
    with pytest.raises(MappingError, match="shape"):
        bounded_lstsq(a, [1, 2], 0, 1)


def test_solving_a_mapping_loads_no_scipy():
    """The Blender extension carries no SciPy: its solve and calibration must not need it."""
    code = (
        "import sys; from facecast.retarget.solve import solve_geometric, set_row; "
        "solve_geometric(rig='mhx-panel', source_schema='arkit52', only=['jawOpen']); "
        "print('scipy' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
