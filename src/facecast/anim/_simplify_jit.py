"""The compiled engine of :mod:`facecast.anim.simplify` (needs numba, the ``fast`` extra).

:func:`greedy` covers one channel, or one aligned group of channels, with the longest Bézier
segments that fit: doubling from the last segment's length, then bisection. A candidate segment
fits a channel when, for some handle-length pair of the grid, the least-squares handle values keep
every sample within the bound. The 1/3 pair is tried first; the others only when the 1/3 fit misses
by less than :data:`RESCUE` times the bound (a far miss is not rescued by other handle lengths).
Compiled on first use and cached on disk by numba.
"""

from __future__ import annotations

import numba as nb
import numpy as np

RESCUE = 3.0
_LAM = 1e-9  # a tiny pull towards the straight line's handles keeps short segments well-posed


@nb.njit(cache=True, inline="always")
def _param(table, n, g, t, fa, fb):
    """Bézier parameter u at frame t of a length-n segment with handle pair g (pair 0 is 1/3,
    where u is linear in time; the others are tabulated up to the table's length)."""
    if g == 0:
        return t / n
    return table[n, g, t]


@nb.njit(cache=True)
def _solve(n, fa, fb, t):
    """u with x(u) = t on a length-n segment with handle lengths fa·n and fb·n (Newton steps
    safeguarded by bisection; x is monotonic for fractions in [0, 1])."""
    x1 = fa * n
    x2 = n - fb * n
    c1 = 3.0 * x1
    c2 = 3.0 * (x2 - 2.0 * x1)
    c3 = n + 3.0 * (x1 - x2)
    lo, hi, u = 0.0, 1.0, t / n
    for _ in range(60):
        f = ((c3 * u + c2) * u + c1) * u - t
        if f == 0.0:
            break
        if f < 0.0:
            lo = u
        else:
            hi = u
        df = (3.0 * c3 * u + 2.0 * c2) * u + c1
        nu = u - f / df if df != 0.0 else -1.0
        if not (lo < nu < hi):
            nu = 0.5 * (lo + hi)
        if abs(nu - u) < 1e-15:
            u = nu
            break
        u = nu
    return u


@nb.njit(cache=True)
def _fit(row, i, n, g, fa, fb, table):
    """Least-squares handle values (a, b) and the largest deviation of one segment."""
    y0 = row[i]
    y3 = row[i + n]
    m11 = m12 = m22 = r1 = r2 = 0.0
    for t in range(n + 1):
        u = _param(table, n, g, t, fa, fb)
        v = 1.0 - u
        b1 = 3.0 * u * v * v
        b2 = 3.0 * u * u * v
        r = row[i + t] - v * v * v * y0 - u * u * u * y3
        m11 += b1 * b1
        m12 += b1 * b2
        m22 += b2 * b2
        r1 += b1 * r
        r2 += b2 * r
    m11 += _LAM
    m22 += _LAM
    r1 += _LAM * (y0 + (y3 - y0) / 3.0)
    r2 += _LAM * (y0 + 2.0 * (y3 - y0) / 3.0)
    det = m11 * m22 - m12 * m12
    a = (m22 * r1 - m12 * r2) / det
    b = (m11 * r2 - m12 * r1) / det
    worst = 0.0
    for t in range(n + 1):
        u = _param(table, n, g, t, fa, fb)
        v = 1.0 - u
        fit = v * v * v * y0 + 3.0 * u * v * v * a + 3.0 * u * u * v * b + u * u * u * y3
        d = abs(fit - row[i + t])
        if d > worst:
            worst = d
    return a, b, worst


@nb.njit(cache=True)
def _fits(data, cols, eps, i, n, fa, fb, table, tg, ta, tb):
    """Whether segment [i, i + n] fits every column; the fitted handles go to tg, ta, tb."""
    for q in range(len(cols)):
        row = data[cols[q]]
        a, b, worst = _fit(row, i, n, 0, fa, fb, table)
        if worst <= eps[q]:
            tg[q], ta[q], tb[q] = 0, a, b
            continue
        if worst > RESCUE * eps[q] or n >= table.shape[0]:
            return False
        found = False
        for g in range(1, len(fa)):
            a, b, worst = _fit(row, i, n, g, fa, fb, table)
            if worst <= eps[q]:
                tg[q], ta[q], tb[q] = g, a, b
                found = True
                break
        if not found:
            return False
    return True


@nb.njit(cache=True)
def build_table(fa, fb, n_max):
    """(n_max + 1, G, n_max + 1) Bézier parameters at the frames of segments up to n_max long."""
    out = np.zeros((n_max + 1, len(fa), n_max + 1))
    for n in range(1, n_max + 1):
        for g in range(len(fa)):
            for t in range(n + 1):
                out[n, g, t] = _solve(float(n), fa[g], fb[g], float(t))
    return out


@nb.njit(cache=True)
def greedy(data, cols, eps, fa, fb, table, out_k, out_g, out_a, out_b):
    """Greedy cover of the columns ``cols`` of ``data`` (channels × frames) with shared keys.

    Writes key frames to ``out_k`` and per segment and column the handle pair and values to
    ``out_g``, ``out_a``, ``out_b``; returns the number of keys.
    """
    k = data.shape[1]
    m = len(cols)
    out_k[0] = 0
    if k <= 1:
        return 1
    nk = 1
    cg = np.zeros(m, np.int64)
    ca = np.empty(m)
    cb = np.empty(m)
    tg = np.zeros(m, np.int64)
    ta = np.empty(m)
    tb = np.empty(m)
    i = 0
    step = 2
    while i < k - 1:
        lo = i + 1
        for q in range(m):
            y0 = data[cols[q], i]
            y1 = data[cols[q], lo]
            cg[q], ca[q], cb[q] = 0, y0 + (y1 - y0) / 3.0, y0 + 2.0 * (y1 - y0) / 3.0
        hi = 0
        while True:  # doubling from the last segment's length
            j = min(i + step, k - 1)
            if _fits(data, cols, eps, i, j - i, fa, fb, table, tg, ta, tb):
                lo = j
                cg[:], ca[:], cb[:] = tg, ta, tb
                if j >= k - 1:
                    break
                step *= 2
            else:
                hi = j
                break
        if hi:
            while hi - lo > 1:  # bisection
                mid = (lo + hi) // 2
                if _fits(data, cols, eps, i, mid - i, fa, fb, table, tg, ta, tb):
                    lo = mid
                    cg[:], ca[:], cb[:] = tg, ta, tb
                else:
                    hi = mid
        out_k[nk] = lo
        out_g[nk - 1, :] = cg
        out_a[nk - 1, :] = ca
        out_b[nk - 1, :] = cb
        nk += 1
        step = max(2, lo - i)
        i = lo
    return nk
