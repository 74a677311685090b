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


def _keys_lockstep(samples: np.ndarray, eps: np.ndarray) -> list[tuple[list[int], list[tuple]]]:
    """The same greedy search as :func:`_keys`, for many independent channels at once.

    Every channel runs its own search (doubling, then bisection, then the next key); each round
    fits one candidate segment per channel, all channels in one set of array operations (segments
    padded to the longest). Returns ``(keys, handles)`` per channel.
    """
    k, c = samples.shape
    ch = np.arange(c)
    i = np.zeros(c, np.int64)  # current key
    step = np.full(c, 2, np.int64)
    lo = np.full(c, 1, np.int64)  # best feasible end so far
    hi = np.zeros(c, np.int64)  # first infeasible end (bisection), 0 = doubling
    best_a = samples[0] + (samples[1] - samples[0]) / 3 if k > 1 else samples[0]
    best_b = samples[0] + 2 * (samples[1] - samples[0]) / 3 if k > 1 else samples[0]
    keys: list[list[int]] = [[0] for _ in range(c)]
    handles: list[list[tuple]] = [[] for _ in range(c)]
    done = np.full(c, k <= 1)

    def accept(m: np.ndarray) -> None:
        nonlocal best_a, best_b
        for q in np.flatnonzero(m):
            keys[q].append(int(lo[q]))
            handles[q].append((float(best_a[q]), float(best_b[q])))
        prev_len = lo - i
        i[m] = lo[m]
        done[m] = i[m] >= k - 1
        step[m] = np.maximum(2, prev_len[m])  # warm start: the last segment's length
        hi[m] = 0
        nxt = np.minimum(i + 1, k - 1)
        lo[m] = nxt[m]
        y0, y1 = samples[i, ch], samples[nxt, ch]
        best_a = np.where(m, y0 + (y1 - y0) / 3, best_a)
        best_b = np.where(m, y0 + 2 * (y1 - y0) / 3, best_b)

    while not done.all():
        act = ~done
        doubling = hi == 0
        # channels at the last frame by doubling, or with nothing left to bisect: take the key,
        # and search on from it in this same round
        finish = act & ((doubling & (lo >= k - 1)) | (~doubling & (hi - lo <= 1)))
        if finish.any():
            accept(finish)
            act = ~done
            if not act.any():
                break
            doubling = hi == 0
        j = np.where(doubling, np.minimum(i + step, k - 1), (lo + hi) // 2)
        idx_c = np.flatnonzero(act)
        length = (j - i)[idx_c]
        a = np.empty(len(idx_c))
        b = np.empty(len(idx_c))
        err = np.empty(len(idx_c))
        # fit channels in buckets of similar segment length, so a few long segments do not pad
        # every short one
        bucket = np.minimum(np.log2(np.maximum(length, 1)).astype(int) // 2, 8)
        for bkt in np.unique(bucket):
            sel = np.flatnonzero(bucket == bkt)
            a[sel], b[sel], err[sel] = _fit_many(samples, i[idx_c[sel]], j[idx_c[sel]], idx_c[sel])
        ok = err <= eps[idx_c]
        jj = j[idx_c]
        good = idx_c[ok]
        lo[good] = jj[ok]
        best_a[good], best_b[good] = a[ok], b[ok]
        dbl = doubling[idx_c]
        step[idx_c[ok & dbl]] *= 2
        bad = idx_c[~ok]
        hi[bad] = jj[~ok]
        # a doubling channel that reached the end feasibly is finished next round (lo == k - 1)
    return [(keys[q], handles[q]) for q in range(c)]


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
    singles = [g[0] for g in grouped if len(g) == 1]
    if singles:
        cols = [index[c] for c in singles]
        for c, (keys, hs) in zip(singles, _keys_lockstep(values[:, cols], eps[cols]), strict=True):
            curves[c] = _curve(frames, values[:, index[c]], keys, hs)
    for g in grouped:
        if len(g) == 1:
            continue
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
