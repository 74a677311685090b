"""Key reduction with a guaranteed maximum error.

Each channel's densely baked samples are covered greedily by the longest Bézier segments that
stay within the error bound: from a key, segment lengths grow by doubling until a fit fails, then a
binary search finds the longest one that fits. A segment keeps its end keys at the sampled values
and puts its handles at 1/3 and 2/3 of the span in time (so time is linear in the Bézier
parameter); the two handle values are the least-squares fit to the samples, and the segment is
accepted only if the largest deviation at every sample is within the bound — the guarantee is
measured, not assumed. With ``align`` the channels of one group share their keys (the paper
group's "Simplify Multiple F-Curves"): a segment must fit every channel of the group.

Curves come back with free handles and evaluate as Blender F-curves (:mod:`facecast.anim.curves`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from facecast.anim.curves import BEZIER, Curve

__all__ = ["SimplifyResult", "fit_segment", "rdp", "simplify_samples"]


def fit_segment(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit one Bézier segment to samples.

    Parameters
    ----------
    s : (L + 1, C) float
        Samples at consecutive frames; the first and last are the keys.

    Returns
    -------
    a, b : (C,) — values of the right handle of the first key and the left handle of the last
    err : (C,) — the largest |fit − sample| over the segment
    """
    n = len(s) - 1
    y0, y3 = s[0], s[-1]
    if n <= 1:
        return y0 + (y3 - y0) / 3, y0 + 2 * (y3 - y0) / 3, np.zeros(s.shape[1])
    u = np.arange(n + 1, dtype=np.float64) / n
    b0, b1, b2, b3 = (1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3
    r = s - b0[:, None] * y0 - b3[:, None] * y3
    # a tiny pull towards the straight line's handles keeps short segments well-posed
    lam = 1e-9
    a_lin, b_lin = y0 + (y3 - y0) / 3, y0 + 2 * (y3 - y0) / 3
    m11, m12, m22 = (b1 * b1).sum() + lam, (b1 * b2).sum(), (b2 * b2).sum() + lam
    r1, r2 = b1 @ r + lam * a_lin, b2 @ r + lam * b_lin
    det = m11 * m22 - m12 * m12
    a = (m22 * r1 - m12 * r2) / det
    b = (m11 * r2 - m12 * r1) / det
    fit = b0[:, None] * y0 + b1[:, None] * a + b2[:, None] * b + b3[:, None] * y3
    return a, b, np.abs(fit - s).max(axis=0)


def _keys(samples: np.ndarray, eps: np.ndarray) -> tuple[list[int], list[tuple]]:
    """Greedy longest-segment cover of (K, C) samples within eps (C,)."""
    k = len(samples)
    keys, handles = [0], []
    i = 0
    while i < k - 1:
        best_j, best = i + 1, fit_segment(samples[i : i + 2])
        step = 2
        bad = None
        while i + step < k:
            fit = fit_segment(samples[i : i + step + 1])
            if (fit[2] <= eps).all():
                best_j, best = i + step, fit
                step *= 2
            else:
                bad = i + step
                break
        if bad is None and best_j < k - 1:
            fit = fit_segment(samples[i:])
            if (fit[2] <= eps).all():
                best_j, best = k - 1, fit
            else:
                bad = k - 1
        if bad is not None:
            lo, hi = best_j, bad
            while hi - lo > 1:
                mid = (lo + hi) // 2
                fit = fit_segment(samples[i : mid + 1])
                if (fit[2] <= eps).all():
                    lo, best = mid, fit
                else:
                    hi = mid
            best_j = lo
        keys.append(best_j)
        handles.append((best[0], best[1]))
        i = best_j
    return keys, handles


def _curve(frames: np.ndarray, values: np.ndarray, keys: list[int], handles: list[tuple]) -> Curve:
    x = frames[keys].astype(np.float64)
    y = values[keys].astype(np.float64)
    n = len(keys)
    left = np.stack([x, y], axis=1)
    right = left.copy()
    for s, (a, b) in enumerate(handles):
        span = x[s + 1] - x[s]
        right[s] = (x[s] + span / 3, a)
        left[s + 1] = (x[s + 1] - span / 3, b)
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

    def worst(self) -> float:
        return max(self.max_error.values()) if self.max_error else 0.0


def simplify_samples(
    frames: np.ndarray,
    values: np.ndarray,
    channels: Sequence[str],
    max_error: float | dict[str, float],
    groups: Sequence[Sequence[str]] | None = None,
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
    """
    frames = np.asarray(frames)
    values = np.asarray(values, dtype=np.float64)
    index = {c: i for i, c in enumerate(channels)}
    eps = np.array(
        [max_error.get(c, 0.0) if isinstance(max_error, dict) else max_error for c in channels]
    )
    grouped = [list(g) for g in (groups or [])]
    seen = {c for g in grouped for c in g}
    grouped += [[c] for c in channels if c not in seen]
    curves: dict[str, Curve] = {}
    for g in grouped:
        cols = [index[c] for c in g]
        keys, handles = _keys(values[:, cols], eps[cols])
        for j, c in enumerate(g):
            hs = [(a[j], b[j]) for a, b in handles]
            curves[c] = _curve(frames, values[:, cols[j]], keys, hs)
    errors = {
        c: float(np.abs(curves[c].evaluate(frames.astype(np.float64)) - values[:, index[c]]).max())
        for c in channels
    }
    return SimplifyResult(
        curves={c: curves[c] for c in channels},
        keys_before=len(frames) * len(channels),
        keys_after=sum(len(curves[c]) for c in channels),
        max_error=errors,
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
