"""Bounded least squares in NumPy: ``min ||A x - b||`` subject to ``lower <= x <= upper``.

The mapping solver (:mod:`facecast.retarget.solve`) needs nothing more from SciPy, so the core
that the Blender extension carries stays free of it (SciPy's wheel alone is 35-40 MB). The method
is Stark & Parker's bounded-variable least squares (BVLS; *Computational Statistics* 10, 1995), an
active-set method that ends at the exact optimum: variables are freed one at a time where the
gradient says the bound holds them back, and the free ones are solved for by ordinary least
squares, stepping back to the nearest bound whenever that solution leaves the box. For a matrix of
full column rank (the solver's has a ridge block) the optimum is unique, so this agrees with
``scipy.optimize.lsq_linear(method="bvls")`` (the tests check it does).

A tall ``A`` is first reduced by its QR factorisation (``||A x - b|| = ||R x - Q^T b||`` up to a
constant), so each step works on an ``n x n`` system whatever the number of rows.
"""

from __future__ import annotations

import numpy as np

from facecast.errors import MappingError


def bounded_lstsq(
    a: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_iter: int | None = None,
) -> np.ndarray:
    """The ``x`` minimising ``||a @ x - b||`` with ``lower <= x <= upper`` (elementwise;
    ``lower[i] == upper[i]`` fixes ``x[i]``). ``max_iter``: outer steps before giving up
    (default ``10 * n``)."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    m, n = a.shape
    lo = np.broadcast_to(np.asarray(lower, np.float64), (n,)).copy()
    hi = np.broadcast_to(np.asarray(upper, np.float64), (n,)).copy()
    if b.shape != (m,):
        raise MappingError(f"b has shape {b.shape}, not ({m},)")
    if np.any(lo > hi) or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise MappingError("bounded least squares: lower > upper, or a value is not finite")
    if m > n:  # reduce to the n x n triangle
        q, r = np.linalg.qr(a)
        a, b = r, q.T @ b
    fixed = lo == hi
    x = np.clip(np.linalg.lstsq(a, b, rcond=None)[0], lo, hi)
    free = ~fixed & (x > lo) & (x < hi)
    scale = max(1.0, float(np.abs(a.T @ b).max(initial=0.0)))
    tol = 1e-12 * scale
    last_freed = -1
    for _ in range(max_iter or 10 * n + 10):
        x = _solve_free(a, b, x, free, lo, hi)
        free &= (x > lo) & (x < hi)
        g = a.T @ (b - a @ x)  # the descent direction: where the bounds hold x back
        want = np.where(~free & ~fixed & (x <= lo), g, 0.0)
        want = np.where(~free & ~fixed & (x >= hi), -g, want)
        if last_freed >= 0 and not free[last_freed]:
            want[last_freed] = 0.0  # it went straight back: do not free it again at once
        j = int(np.argmax(want))
        if want[j] <= tol:
            return x
        free[j] = True
        last_freed = j
    raise MappingError(f"bounded least squares did not converge in {max_iter or 10 * n + 10} steps")


def _solve_free(a, b, x, free, lo, hi) -> np.ndarray:
    """The free variables solved for with the bound ones held, stepping back into the box (and
    binding what reaches a bound) until the solution is inside."""
    x = x.copy()
    for _ in range(len(x) + 1):
        if not free.any():
            return x
        rhs = b - a[:, ~free] @ x[~free]
        z = np.linalg.lstsq(a[:, free], rhs, rcond=None)[0]
        new = x.copy()
        new[free] = z
        out = free & ((new < lo) | (new > hi))
        if not out.any():
            return new
        d = new - x
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d < 0, (lo - x) / d, np.where(d > 0, (hi - x) / d, np.inf))
        alpha = float(np.clip(t[out].min(), 0.0, 1.0))
        x = np.clip(x + alpha * d, lo, hi)
        hit = out & (t <= alpha + 1e-15)
        x[hit & (d < 0)] = lo[hit & (d < 0)]
        x[hit & (d > 0)] = hi[hit & (d > 0)]
        free = free & ~hit & (x > lo) & (x < hi)
    return x
