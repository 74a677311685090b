"""Key reduction with a guaranteed maximum error.

Each channel's densely baked samples are covered greedily by the longest Bézier segments that
stay within the error bound: from a key, segment lengths grow by doubling (from the last segment's
length) until a fit fails, then a binary search finds the longest one that fits. Keys stay at
sampled frames and values (as with Blender's decimate). Within a segment the two handle values are
the least-squares fit to the samples, for a handle *length* pair taken from a small grid of
fractions of the span (:data:`HANDLE_FRACTIONS`, tried in order, 1/3 first — with 1/3 time is
linear in the Bézier parameter); a segment is accepted only if the largest deviation at every
sample is within the bound, so the guarantee is measured, not assumed. With ``align`` the channels
of one group share their keys (the paper group's "Simplify Multiple F-Curves"): a segment must fit
every channel of the group, each with its own handles.

Two engines give the same kind of result:

- with `numba <https://numba.pydata.org>`_ installed (the ``fast`` extra), a compiled greedy
  search per channel (group) that tries the whole handle grid;
- without it, a NumPy search that runs all channels in lockstep, one candidate segment per channel
  and round, with 1/3 handles only (more keys, same guarantee).

Curves come back with free handles and evaluate as Blender F-curves (:mod:`facecast.anim.curves`).
"""

from __future__ import annotations

import atexit
import itertools
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from facecast.anim.curves import BEZIER, Curve
from facecast.errors import EnvironmentMissing, FacecastError


def _load_compiled():
    """The compiled engine, or None without numba. numba caches compiled code next to the module
    or in the home folder; where neither is writable (a read-only install, no home), the cache
    goes to a fresh temporary folder, removed when the process exits, and where that fails too
    the NumPy engine is used."""
    try:
        from facecast.anim import _simplify_jit as jit
    except ImportError:  # pragma: no cover - exercised where numba is absent
        return None
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        try:
            import numba.core.config

            cache = tempfile.mkdtemp(prefix="facecast-numba-")
            atexit.register(shutil.rmtree, cache, ignore_errors=True)
            os.environ["NUMBA_CACHE_DIR"] = cache
            numba.core.config.reload_config()
            from facecast.anim import _simplify_jit as jit
        except (OSError, RuntimeError):
            return None
    return jit


_simplify_jit = _load_compiled()

__all__ = [
    "HANDLE_FRACTIONS",
    "SimplifyResult",
    "fit_segment",
    "have_compiled_engine",
    "rdp",
    "simplify_samples",
]

#: Handle lengths tried, as fractions of a segment's span (left and right independently).
HANDLE_FRACTIONS = (1 / 3, 0.15, 0.6, 1.0)
_GRID = tuple(itertools.product(HANDLE_FRACTIONS, repeat=2))
_TABLE_MAX = 256  # segments up to this many frames use tabulated Bézier parameters


def have_compiled_engine() -> bool:
    """Whether the compiled (numba) engine is available."""
    return _simplify_jit is not None


def fit_segment(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit one Bézier segment (1/3 handles) to samples, every channel.

    Parameters
    ----------
    s : (L + 1, C) float
        Samples at consecutive frames; the first and last are the keys.

    Returns
    -------
    a, b : (C,) — values of the right handle of the first key and the left handle of the last
    err : (C,) — the largest |fit − sample| over the segment
    """
    s = np.asarray(s, dtype=np.float64)
    c = s.shape[1]
    if len(s) < 2:  # a single key: nothing to fit
        return s[0].copy(), s[0].copy(), np.zeros(c)
    return _fit_many(s, np.zeros(c, np.int64), np.full(c, len(s) - 1, np.int64), np.arange(c))


def _fit_many(
    samples: np.ndarray, start: np.ndarray, stop: np.ndarray, col: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`fit_segment` for many (start, stop, channel) segments at once (padded arrays)."""
    k = len(samples)
    length = stop - start
    off = np.arange(int(length.max()) + 1)
    mask = off[None, :] <= length[:, None]
    s = samples[np.minimum(start[:, None] + off[None, :], k - 1), col[:, None]]
    # u = 0 past a segment's end: there b1 = b2 = b3 = 0, so the sums need no mask
    u = np.where(mask, off[None, :] / length[:, None], 0.0)
    v = 1.0 - u
    uu, vv = u * u, v * v
    b0, b1, b2, b3 = vv * v, 3.0 * u * vv, 3.0 * uu * v, uu * u
    y0 = samples[start, col][:, None]
    y3 = samples[stop, col][:, None]
    r = s - b0 * y0 - b3 * y3
    lam = 1e-9
    a_lin, b_lin = y0[:, 0] + (y3 - y0)[:, 0] / 3, y0[:, 0] + 2 * (y3 - y0)[:, 0] / 3
    m11 = np.einsum("ij,ij->i", b1, b1) + lam
    m12 = np.einsum("ij,ij->i", b1, b2)
    m22 = np.einsum("ij,ij->i", b2, b2) + lam
    r1 = np.einsum("ij,ij->i", b1, r) + lam * a_lin
    r2 = np.einsum("ij,ij->i", b2, r) + lam * b_lin
    det = m11 * m22 - m12 * m12
    a = (m22 * r1 - m12 * r2) / det
    b = (m11 * r2 - m12 * r1) / det
    dev = np.abs(b1 * a[:, None] + b2 * b[:, None] - r)
    return a, b, np.where(mask, dev, 0.0).max(1)


def _lockstep(samples: np.ndarray, eps: np.ndarray, units: list[list[int]]):
    """NumPy engine: every unit (a channel or an aligned group) runs its own greedy search;
    each round fits one candidate segment per unit, all at once (padded arrays, in buckets of
    similar length). Handles at 1/3 only. Returns (keys per unit, (g, a, b) per column and
    segment)."""
    k, ncol = samples.shape
    nu = len(units)
    sizes = np.array([len(u) for u in units], np.int64)
    ucol = np.concatenate([np.asarray(u, np.int64) for u in units])
    ustart = np.r_[0, np.cumsum(sizes)[:-1]]
    i = np.zeros(nu, np.int64)  # current key
    lo = np.full(nu, min(1, k - 1), np.int64)  # best feasible end so far
    hi = np.zeros(nu, np.int64)  # first infeasible end (bisection); 0 while doubling
    step = np.full(nu, 2, np.int64)
    done = np.full(nu, k <= 1)
    nxt = min(1, k - 1)
    ba = samples[0] + (samples[nxt] - samples[0]) / 3
    bb = samples[0] + 2 * (samples[nxt] - samples[0]) / 3
    keys: list[list[int]] = [[0] for _ in range(nu)]
    segs: list[list[tuple]] = [[] for _ in range(ncol)]

    def columns(us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rep = np.repeat(np.arange(len(us)), sizes[us])
        first = np.repeat(np.cumsum(sizes[us]) - sizes[us], sizes[us])
        return rep, ucol[ustart[us][rep] + np.arange(len(rep)) - first]

    def accept(us: np.ndarray) -> None:
        for q in us.tolist():
            keys[q].append(int(lo[q]))
        rep, cc = columns(us)
        for c, a, b in zip(cc.tolist(), ba[cc].tolist(), bb[cc].tolist(), strict=True):
            segs[c].append((0, a, b))
        prev = lo[us] - i[us]
        i[us] = lo[us]
        done[us] = i[us] >= k - 1
        step[us] = np.maximum(2, prev)  # warm start: the last segment's length
        hi[us] = 0
        lo[us] = np.minimum(i[us] + 1, k - 1)
        y0, y1 = samples[i[us][rep], cc], samples[lo[us][rep], cc]
        ba[cc], bb[cc] = y0 + (y1 - y0) / 3, y0 + 2 * (y1 - y0) / 3

    while not done.all():
        doubling = hi == 0
        finish = ~done & ((doubling & (lo >= k - 1)) | (~doubling & (hi - lo <= 1)))
        if finish.any():
            accept(np.flatnonzero(finish))
            if done.all():
                break
            doubling = hi == 0
        us = np.flatnonzero(~done)
        j = np.where(doubling[us], np.minimum(i[us] + step[us], k - 1), (lo[us] + hi[us]) // 2)
        rep, cc = columns(us)
        start, stop = i[us][rep], j[rep]
        a = np.empty(len(cc))
        b = np.empty(len(cc))
        err = np.empty(len(cc))
        # buckets of similar segment length, so a few long segments do not pad every short one
        length = stop - start
        bucket = np.minimum(np.log2(np.maximum(length, 1)).astype(int) // 2, 8)
        for bk in np.unique(bucket):
            sel = np.flatnonzero(bucket == bk)
            a[sel], b[sel], err[sel] = _fit_many(samples, start[sel], stop[sel], cc[sel])
        ok = np.ones(len(us), bool)
        np.logical_and.at(ok, rep, err <= eps[cc])
        lo[us[ok]] = j[ok]
        fit = ok[rep]
        ba[cc[fit]], bb[cc[fit]] = a[fit], b[fit]
        step[us[ok & doubling[us]]] *= 2
        hi[us[~ok]] = j[~ok]
    return keys, segs


@lru_cache(maxsize=2)
def _u_table(grid: tuple) -> np.ndarray:
    """(N + 1, G, N + 1) Bézier parameter u at each frame of a length-n segment (n ≤ N), per
    handle pair of the grid, solved from x(u) = frame as Blender does."""
    fa = np.array([p[0] for p in grid])
    fb = np.array([p[1] for p in grid])
    return _simplify_jit.build_table(fa, fb, _TABLE_MAX)


def _compiled(samples: np.ndarray, eps: np.ndarray, units: list[list[int]], grid: tuple):
    """numba engine: one compiled greedy search per unit, trying every handle pair."""
    k, ncol = samples.shape
    fa = np.array([p[0] for p in grid])
    fb = np.array([p[1] for p in grid])
    table = _u_table(grid)
    data = np.ascontiguousarray(samples.T)
    keys: list[list[int]] = []
    segs: list[list[tuple]] = [[] for _ in range(ncol)]
    for unit in units:
        cols = np.asarray(unit, np.int64)
        out_k = np.empty(k, np.int64)
        out_g = np.empty((k, len(cols)), np.int64)
        out_a = np.empty((k, len(cols)))
        out_b = np.empty((k, len(cols)))
        n = _simplify_jit.greedy(data, cols, eps[cols], fa, fb, table, out_k, out_g, out_a, out_b)
        keys.append(out_k[:n].tolist())
        for q, c in enumerate(unit):
            segs[c] = list(
                zip(out_g[: n - 1, q].tolist(), out_a[: n - 1, q].tolist(),
                    out_b[: n - 1, q].tolist(), strict=True)
            )  # fmt: skip
    return keys, segs


def _curve(frames: np.ndarray, values: np.ndarray, keys: list[int], segs: list[tuple]) -> Curve:
    x = frames[keys].astype(np.float64)
    y = values[keys].astype(np.float64)
    n = len(keys)
    left = np.stack([x, y], axis=1)
    right = left.copy()
    for s, (g, a, b) in enumerate(segs):
        span = x[s + 1] - x[s]
        fa, fb = _GRID[g]
        right[s] = (x[s] + fa * span, a)
        left[s + 1] = (x[s + 1] - fb * span, b)
    if n:
        left[0], right[-1] = (x[0] - 1, y[0]), (x[-1] + 1, y[-1])
    return Curve(x, y, np.full(n, BEZIER, np.int8), left, right, np.zeros(n, bool))


@dataclass(frozen=True)
class SimplifyResult:
    """Simplified curves and what the simplification did."""

    curves: dict[str, Curve]
    keys_before: int
    keys_after: int
    max_error: dict[str, float]  # measured at every original frame
    engine: str = "numpy"

    def worst(self) -> float:
        return max(self.max_error.values()) if self.max_error else 0.0


def simplify_samples(
    frames: np.ndarray,
    values: np.ndarray,
    channels: Sequence[str],
    max_error: float | dict[str, float],
    groups: Sequence[Sequence[str]] | None = None,
    engine: str = "auto",
) -> SimplifyResult:
    """Simplify baked samples.

    Parameters
    ----------
    frames : (K,) — frame numbers
    values : (K, C) — one column per channel in ``channels``
    max_error : float or {channel: float}
        Largest allowed deviation, in the channel's rig units.
    groups : list of channel lists, optional
        Channels that share their keys; channels in no group are simplified alone.
    engine : "auto", "compiled" or "numpy"
        "auto" uses the compiled engine when numba is installed.
    """
    frames = np.asarray(frames)
    values = np.asarray(values, dtype=np.float64)
    index = {c: i for i, c in enumerate(channels)}
    eps = np.array(
        [max_error.get(c, 0.0) if isinstance(max_error, dict) else max_error for c in channels],
        dtype=np.float64,
    )
    grouped = [list(g) for g in (groups or [])]
    seen = {c for g in grouped for c in g}
    grouped += [[c] for c in channels if c not in seen]
    units = [[index[c] for c in g] for g in grouped]
    if engine == "auto":
        engine = "compiled" if _simplify_jit is not None else "numpy"
    if engine == "compiled":
        if _simplify_jit is None:
            raise EnvironmentMissing(
                "the compiled engine needs numba: pip install 'facecast[fast]'"
            )
        unit_keys, segs = _compiled(values, eps, units, _GRID)
    elif engine == "numpy":
        unit_keys, segs = _lockstep(values, eps, units)
    else:
        raise FacecastError(f"unknown engine {engine!r} (auto, compiled or numpy)")
    curves: dict[str, Curve] = {}
    for unit, keys in zip(units, unit_keys, strict=True):
        for col in unit:
            curves[channels[col]] = _curve(frames, values[:, col], keys, segs[col])
    t = frames.astype(np.float64)
    errors = {c: float(np.abs(curves[c].evaluate(t) - values[:, index[c]]).max()) for c in channels}
    return SimplifyResult(
        curves={c: curves[c] for c in channels},
        keys_before=len(frames) * len(channels),
        keys_after=sum(len(curves[c]) for c in channels),
        max_error=errors,
        engine=engine,
    )


def rdp(x: np.ndarray, y: np.ndarray, eps: float) -> np.ndarray:
    """Ramer–Douglas–Peucker on a polyline (vertical distance, as for an F-curve with linear
    keys): indices of the kept points. The baseline of ``benchmarks/simplify.py``."""
    keep = np.zeros(len(x), bool)
    keep[[0, -1]] = True
    stack = [(0, len(x) - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg = slice(a + 1, b)
        line = y[a] + (y[b] - y[a]) * (x[seg] - x[a]) / (x[b] - x[a])
        d = np.abs(y[seg] - line)
        m = int(np.argmax(d))
        if d[m] > eps:
            k = a + 1 + m
            keep[k] = True
            stack += [(a, k), (k, b)]
    return np.flatnonzero(keep)
