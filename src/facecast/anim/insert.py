"""Inserting one take's curves into another at a frame, with blended boundaries (Gesticon clips,
punch-in from another take)."""

from __future__ import annotations

import numpy as np

from facecast.anim.curves import LINEAR, Curve
from facecast.anim.store import curves_from_set, sample, set_from_curves
from facecast.errors import TakeError
from facecast.takes import Take

__all__ = ["insert_curves"]


def insert_curves(target: Take, clip: Take, at: int, blend: int = 5, channels=None) -> Take:
    """``target`` with ``clip``'s curves laid over it from frame ``at``.

    Over the clip's length the result is the clip, except for ``blend`` frames at each end where it
    crossfades linearly from and back to the target (continuity at both boundaries). Channels
    outside ``channels`` (default: all the clip and target share) keep the target's curves.
    The affected channels are written as one linear key per frame.
    """
    if target.curves is None or clip.curves is None:
        raise TakeError("both takes need curves (facecast bake)")
    if target.curves.fps != clip.curves.fps:
        raise TakeError(f"frame rates differ: {target.curves.fps:g} and {clip.curves.fps:g}")
    if at < 0:
        raise TakeError(f"frame {at} is before the take starts")
    tc, cc = curves_from_set(target.curves), curves_from_set(clip.curves)
    names = [n for n in (channels or tc) if n in tc and n in cc]
    if not names:
        raise TakeError("the clip and the take share no rig channel")
    clip_len = int(max(c.x[-1] for c in cc.values()))
    end = max(int(max(c.x[-1] for c in tc.values())), at + clip_len)
    frames = np.arange(0, end + 1, dtype=np.float64)
    base = sample(tc, frames, names)
    local = np.clip(frames - at, 0, clip_len)
    over = sample(cc, local, names)
    inside = (frames >= at) & (frames <= at + clip_len)
    b = max(int(blend), 0)
    w = np.where(inside, 1.0, 0.0)
    if b:
        ramp_in = np.clip((frames - at) / b, 0, 1)
        ramp_out = np.clip((at + clip_len - frames) / b, 0, 1)
        w = w * np.minimum(ramp_in, ramp_out)
    mixed = base * (1 - w[:, None]) + over * w[:, None]
    out = dict(tc)
    for j, n in enumerate(names):
        out[n] = Curve(frames, mixed[:, j], np.full(len(frames), LINEAR, np.int8))
    meta = {**target.curves.meta, "inserted": {"at": at, "frames": clip_len + 1, "blend": b}}
    return target.with_curves(set_from_curves(out, target.curves.fps, meta))
