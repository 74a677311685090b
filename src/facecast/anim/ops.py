"""Take-level authoring operations on a Take in memory: bake, simplify, sample (the file-level
operations over them are :mod:`facecast.pipeline`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facecast.anim.bake import OneEuro, bake
from facecast.anim.simplify import simplify_samples
from facecast.anim.store import curves_from_baked, curves_from_set, sample, set_from_curves
from facecast.checks import frame_rate, positive
from facecast.errors import TakeError
from facecast.retarget.mapping import DEFAULT_MAPPING
from facecast.rig import load_rig
from facecast.takes import Take

__all__ = ["Simplified", "baked", "kept_layers", "sampled_table", "simplified"]


def baked(
    take: Take,
    fps: float = 30.0,
    mapping: str = DEFAULT_MAPPING,
    rig: str | None = None,
    filter: OneEuro | None = None,
    made_by: str = "bake",
) -> Take:
    """``take`` with its raw frames baked onto the rig as curves at ``fps``; the offset layers of
    an earlier bake are re-applied over the new capture (:func:`kept_layers`). Nothing is
    written: :func:`facecast.pipeline.bake_take` is the file-level operation."""
    result = bake(take, mapping, rig, fps, filter=filter)
    meta = {
        "rig": result.rig.id,
        "mapping": result.mapping,
        "made_by": made_by,
        "filter": None if filter is None else filter.__dict__,
    }
    kept = kept_layers(take, fps, result.rig.channels)
    if kept:
        meta["layers"] = kept
    return take.with_curves(set_from_curves(curves_from_baked(result), fps, meta))


def kept_layers(take: Take, fps: float, channels: tuple[str, ...]) -> list[dict]:
    """The offset layers of ``take`` (an earlier bake) to re-apply over a new bake at ``fps`` on a
    rig with ``channels``: key frames moved to the new rate, keys of channels the new rig does
    not have dropped (an empty layer stays, so its name and flags do)."""
    if take.curves is None:
        return []
    scale = fps / take.curves.fps
    out = []
    for lay in take.curves.meta.get("layers", []):
        keys = {ch: [[k[0] * scale, k[1]] for k in ks]
                for ch, ks in lay.get("keys", {}).items() if ch in channels}  # fmt: skip
        out.append({**lay, "keys": keys})
    return out


@dataclass(frozen=True)
class Simplified:
    """What :func:`simplified` made: the take and the key counts before and after."""

    take: Take
    keys_before: int
    keys_after: int
    max_error: float


def simplified(take: Take, max_error: float, align: bool = False) -> Simplified:
    """``take`` with its curves simplified within ``max_error`` rig units (measured at every
    frame); ``align`` keeps the keys of one control's axes on the same frames."""
    positive(max_error, "--max-error", TakeError)
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")
    cs = take.curves
    curves = curves_from_set(cs)
    first = min(float(c.x[0]) for c in curves.values() if len(c))
    last = max(float(c.x[-1]) for c in curves.values() if len(c))
    frames = np.arange(np.floor(first), np.floor(last) + 1)
    values = sample(curves, frames, cs.channels)
    groups = None
    if align:
        rig = load_rig(cs.meta.get("rig", "mhx-panel"))
        groups = [[f"{c.name}.{a}" for a in c.axes] for c in rig.controls]
        groups = [[n for n in g if n in cs.channels] for g in groups]
    res = simplify_samples(frames, values, list(cs.channels), max_error, groups)
    meta = {**cs.meta, "made_by": "simplify", "max_error": max_error, "aligned": align}
    out = take.with_curves(set_from_curves(res.curves, cs.fps, meta))
    return Simplified(out, cs.keys, res.keys_after, res.worst())


def sampled_table(take: Take, fps: float | None = None) -> tuple[list[str], np.ndarray]:
    """Columns ``frame,time`` then every rig channel, at every frame of the curves."""
    if take.curves is None:
        raise TakeError("the take has no curves: run facecast bake first")
    from facecast.anim.edit import combined_curves

    cs = take.curves
    rate = cs.fps if fps is None else frame_rate(fps, "the frame rate (--fps)", TakeError)
    curves = combined_curves(take)  # capture + active layers
    last = max(float(c.x[-1]) for c in curves.values() if len(c)) / cs.fps
    frames = np.arange(int(np.floor(last * rate + 1e-9)) + 1)
    scene = frames * cs.fps / rate
    values = sample(curves, scene, cs.channels)
    table = np.column_stack([frames, frames / rate, values])
    return ["frame", "time", *cs.channels], table
