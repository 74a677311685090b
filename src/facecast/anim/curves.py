"""Keyframe curves that evaluate exactly as Blender's F-curves do.

A :class:`Curve` holds keys (frame, value), an interpolation per key (constant, linear or Bézier,
for the segment that starts at the key) and Bézier handles. Handles default to Blender's
*auto-clamped* handles with constant extrapolation, the default of keys inserted in Blender:

- for a key P with neighbours A (before) and B (after) — mirrored through P at the ends —
  ``t = (B − P)/(B.x − P.x) + (P − A)/(P.x − A.x)`` (zero spans count as 1); the handles lie along
  ``t`` at ``min(P.x − A.x, 5 (B.x − P.x))`` and ``min(B.x − P.x, 5 …)`` divided by
  ``2.5614 · t.x``;
- *clamped*: at a local extremum both handles are flat; otherwise a handle that would pass its
  neighbour's value is set to it and the other handle is kept collinear;
- the first and last keys get flat handles (constant extrapolation).

A Bézier segment is evaluated as Blender does: handles longer than the segment are scaled back so
the curve cannot loop in time, the cubic ``x(u) = frame`` is solved for ``u`` and ``y(u)``
returned. Before the first key and after the last the curve is constant. Everything is vectorised
over evaluation times; tests compare with Blender's own evaluation of the same keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from facecast.errors import TakeError

__all__ = ["BEZIER", "CONSTANT", "LINEAR", "Curve", "auto_clamped_handles", "evaluate_many"]

CONSTANT, LINEAR, BEZIER = 0, 1, 2
_HANDLE_FACTOR = 2.5614


def auto_clamped_handles(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Blender's auto-clamped handles for keys ``(x, y)`` (see module docstring).

    Parameters
    ----------
    x, y : (N,) float
        Key frames (increasing) and values.

    Returns
    -------
    left, right : (N, 2) float64
        Handle positions (frame, value).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = len(x)
    p = np.stack([x, y], axis=1)
    if n < 2:
        return p.copy(), p.copy()
    prev = np.empty_like(p)
    nxt = np.empty_like(p)
    prev[1:], nxt[:-1] = p[:-1], p[1:]
    prev[0] = 2 * p[0] - p[1]  # mirrored neighbours at the ends
    nxt[-1] = 2 * p[-1] - p[-2]
    da, db = p - prev, nxt - p
    la = np.where(da[:, 0] == 0, 1.0, da[:, 0])
    lb = np.where(db[:, 0] == 0, 1.0, db[:, 0])
    t = db / lb[:, None] + da / la[:, None]
    length = t[:, 0] * _HANDLE_FACTOR
    la = np.minimum(la, 5.0 * lb)
    lb = np.minimum(lb, 5.0 * la)
    ok = length != 0
    safe = np.where(ok, length, 1.0)
    left = np.where(ok[:, None], p - t * (la / safe)[:, None], p)
    right = np.where(ok[:, None], p + t * (lb / safe)[:, None], p)
    # clamping, interior keys only
    inner = np.zeros(n, bool)
    inner[1:-1] = True
    d1 = prev[:, 1] - y
    d2 = nxt[:, 1] - y
    extremum = inner & (((d1 <= 0) & (d2 <= 0)) | ((d1 >= 0) & (d2 >= 0)))
    left[extremum, 1] = y[extremum]
    right[extremum, 1] = y[extremum]
    mono = inner & ~extremum & ok
    rising = d1 <= 0  # previous key lower: left handle must not go below it
    lv = mono & np.where(rising, prev[:, 1] > left[:, 1], prev[:, 1] < left[:, 1])
    left[lv, 1] = prev[lv, 1]
    rv = mono & np.where(rising, nxt[:, 1] < right[:, 1], nxt[:, 1] > right[:, 1])
    right[rv, 1] = nxt[rv, 1]
    h1x = left[:, 0] - x
    h2x = x - right[:, 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        fix_right = lv  # keep the handles collinear with the one that was clamped
        right[fix_right, 1] = (y + (y - left[:, 1]) / h1x * h2x)[fix_right]
        fix_left = rv & ~lv
        left[fix_left, 1] = (y + (y - right[:, 1]) / h2x * h1x)[fix_left]
    # constant extrapolation: the first and last keys are flat
    for i in (0, n - 1):
        left[i, 1] = right[i, 1] = y[i]
    return left, right


def _solve_u(x: np.ndarray, x0, x1, x2, x3) -> np.ndarray:
    """Parameter u in [0, 1] of the cubic Bézier x(u) = x (monotonic after correction).

    Newton steps safeguarded by bisection, each point until it is within 1e-10 frames (only
    the points not yet converged are iterated; where x is linear in u that is after one step)."""
    x, x0, x1, x2, x3 = np.broadcast_arrays(
        *(np.asarray(v, np.float64) for v in (x, x0, x1, x2, x3))
    )
    c1 = 3 * (x1 - x0)
    c2 = 3 * (x0 - 2 * x1 + x2)
    c3 = x3 - x0 + 3 * (x1 - x2)
    u = np.clip((x - x0) / np.where(x3 > x0, x3 - x0, 1.0), 0.0, 1.0)
    lo = np.zeros_like(u)
    hi = np.ones_like(u)
    idx = np.arange(u.size)
    uf, lof, hif = u.ravel(), lo.ravel(), hi.ravel()
    c1, c2, c3, x0, xf = c1.ravel(), c2.ravel(), c3.ravel(), x0.ravel(), x.ravel()
    for _ in range(80):
        v = uf[idx]
        a1, a2, a3 = c1[idx], c2[idx], c3[idx]
        f = ((a3 * v + a2) * v + a1) * v + x0[idx] - xf[idx]
        live = np.abs(f) >= 1e-10
        if not live.any():
            break
        idx, v, f, a1, a2, a3 = idx[live], v[live], f[live], a1[live], a2[live], a3[live]
        lo_, hi_ = np.where(f < 0, v, lof[idx]), np.where(f > 0, v, hif[idx])
        lof[idx], hif[idx] = lo_, hi_
        df = (3 * a3 * v + 2 * a2) * v + a1
        with np.errstate(invalid="ignore", divide="ignore"):
            step = v - f / df
        bad = ~np.isfinite(step) | (step <= lo_) | (step >= hi_)
        uf[idx] = np.where(bad, (lo_ + hi_) / 2, step)
    return uf.reshape(u.shape)


@dataclass(eq=False)
class Curve:
    """One animated channel.

    Attributes
    ----------
    x : (N,) float64 — key frames, increasing
    y : (N,) float64 — key values
    interp : (N,) int8 — interpolation of the segment starting at each key
    left, right : (N, 2) float64 — Bézier handles (frame, value)
    auto : (N,) bool — handles recomputed as auto-clamped when keys change
    """

    x: np.ndarray
    y: np.ndarray
    interp: np.ndarray | None = None
    left: np.ndarray | None = None
    right: np.ndarray | None = None
    auto: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        self.x = np.asarray(self.x, dtype=np.float64).copy()
        self.y = np.asarray(self.y, dtype=np.float64).copy()
        n = len(self.x)
        if self.y.shape != (n,):
            raise TakeError(f"x and y must have the same length ({n} and {len(self.y)})")
        if n > 1 and not (np.diff(self.x) > 0).all():
            raise TakeError("key frames must be strictly increasing")
        self.interp = (
            np.full(n, BEZIER, np.int8) if self.interp is None else np.asarray(self.interp, np.int8)
        )
        if self.auto is None:
            self.auto = np.ones(n, bool) if self.left is None else np.zeros(n, bool)
        if self.left is None or self.right is None:
            self.left, self.right = auto_clamped_handles(self.x, self.y)
        else:
            self.left = np.asarray(self.left, dtype=np.float64).copy()
            self.right = np.asarray(self.right, dtype=np.float64).copy()
            self.recalc_handles()

    def __len__(self) -> int:
        return len(self.x)

    def recalc_handles(self) -> None:
        """Recompute the auto-clamped handles of keys flagged ``auto`` (after edits)."""
        if self.auto.any():
            left, right = auto_clamped_handles(self.x, self.y)
            self.left[self.auto] = left[self.auto]
            self.right[self.auto] = right[self.auto]

    def copy(self) -> Curve:
        return Curve(self.x, self.y, self.interp.copy(), self.left, self.right, self.auto.copy())

    def evaluate(self, frames: np.ndarray) -> np.ndarray:
        """Values at ``frames`` (any shape), as Blender evaluates the F-curve."""
        f = np.asarray(frames, dtype=np.float64)
        flat = f.ravel()
        n = len(self.x)
        if n == 0:
            return np.zeros_like(f)
        if n == 1:
            return np.full_like(f, self.y[0])
        seg = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, n - 2)
        x0, x3 = self.x[seg], self.x[seg + 1]
        y0, y3 = self.y[seg], self.y[seg + 1]
        out = np.empty_like(flat)
        kind = self.interp[seg]
        const = kind == CONSTANT
        out[const] = y0[const]
        lin = kind == LINEAR
        out[lin] = (y0 + (y3 - y0) * (flat - x0) / (x3 - x0))[lin]
        bz = kind == BEZIER
        if bz.any():
            s = seg[bz]
            p1 = self.right[s].copy()
            p2 = self.left[s + 1].copy()
            a0, a3 = x0[bz], x3[bz]
            b0, b3 = y0[bz], y3[bz]
            span = a3 - a0
            # correct handles that reach past the neighbouring key in time (no looping)
            len1 = np.abs(a0 - p1[:, 0])
            len2 = np.abs(b3 * 0 + a3 - p2[:, 0])
            f1 = np.where(len1 > span, span / np.where(len1 > 0, len1, 1), 1.0)
            f2 = np.where(len2 > span, span / np.where(len2 > 0, len2, 1), 1.0)
            p1[:, 0] = a0 + f1 * (p1[:, 0] - a0)
            p1[:, 1] = b0 + f1 * (p1[:, 1] - b0)
            p2[:, 0] = a3 + f2 * (p2[:, 0] - a3)
            p2[:, 1] = b3 + f2 * (p2[:, 1] - b3)
            u = _solve_u(flat[bz], a0, p1[:, 0], p2[:, 0], a3)
            c1 = 3 * (p1[:, 1] - b0)
            c2 = 3 * (b0 - 2 * p1[:, 1] + p2[:, 1])
            c3 = b3 - b0 + 3 * (p1[:, 1] - p2[:, 1])
            out[bz] = ((c3 * u + c2) * u + c1) * u + b0
        out[flat <= self.x[0]] = self.y[0]
        out[flat >= self.x[-1]] = self.y[-1]
        return out.reshape(f.shape)


def evaluate_many(curves: list[Curve], frames: np.ndarray) -> np.ndarray:
    """(T, C) values of several curves at the same frames."""
    return np.stack([c.evaluate(frames) for c in curves], axis=1)
