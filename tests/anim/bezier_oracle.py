"""An independent evaluator of facecast's curves, for the simplifier's error bound.

Written from the definition, not from ``facecast.anim.curves``: a segment between keys i and
i+1 is constant, linear, or the cubic Bézier through (x_i, y_i), right handle i, left handle
i+1, (x_i+1, y_i+1); the value at a frame is y(t) where x(t) equals the frame, t found by
bisection (60 halvings: exact to float precision for x(t) monotonic, which the handles inside
their segment make it). Before the first key and after the last the end values hold."""

from __future__ import annotations

import numpy as np


def _bezier(p0, p1, p2, p3, t):
    s = 1.0 - t
    return s**3 * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 + t**3 * p3


def evaluate(curve, frames: np.ndarray) -> np.ndarray:
    x, y = np.asarray(curve.x, float), np.asarray(curve.y, float)
    left, right = np.asarray(curve.left, float), np.asarray(curve.right, float)
    interp = np.asarray(curve.interp)
    out = np.empty(len(frames))
    for k, f in enumerate(np.asarray(frames, float)):
        if len(x) == 1 or f <= x[0]:
            out[k] = y[0]
            continue
        if f >= x[-1]:
            out[k] = y[-1]
            continue
        i = int(np.searchsorted(x, f, side="right") - 1)
        if interp[i] == 0:  # constant
            out[k] = y[i]
        elif interp[i] == 1:  # linear
            out[k] = y[i] + (y[i + 1] - y[i]) * (f - x[i]) / (x[i + 1] - x[i])
        else:
            lo, hi = 0.0, 1.0
            for _ in range(60):
                mid = (lo + hi) / 2
                if _bezier(x[i], right[i, 0], left[i + 1, 0], x[i + 1], mid) < f:
                    lo = mid
                else:
                    hi = mid
            t = (lo + hi) / 2
            out[k] = _bezier(y[i], right[i, 1], left[i + 1, 1], y[i + 1], t)
    return out


def worst_error(curves: dict, frames, values, names) -> float:
    """The largest |curve − sample| over every channel and frame, measured here."""
    frames = np.asarray(frames, float)
    return max(
        float(np.max(np.abs(evaluate(curves[n], frames) - np.asarray(values)[:, j])))
        for j, n in enumerate(names)
    )
