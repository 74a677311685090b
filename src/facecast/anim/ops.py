"""Take-level authoring operations shared by the CLI and scripts: bake, simplify, sample."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.anim.bake import OneEuro, bake
from facecast.anim.simplify import simplify_samples
from facecast.anim.store import curves_from_baked, curves_from_set, sample, set_from_curves
from facecast.checks import frame_rate, positive
from facecast.errors import TakeError
from facecast.retarget.mapping import DEFAULT_MAPPING
from facecast.rig import load_rig
from facecast.takes import Take

__all__ = [
    "SimplifyReport",
    "bake_take",
    "baked_take",
    "kept_layers",
    "sampled_table",
    "simplify_take",
]


def bake_take(
    path: str | os.PathLike,
    fps: float = 30.0,
    mapping: str = DEFAULT_MAPPING,
    rig: str | None = None,
    filter: OneEuro | None = None,
    output: str | os.PathLike | None = None,
) -> Take:
    """Bake a take's raw frames onto the rig; writes the take (in place unless ``output``). ``path``
    may be any frame file (:func:`~facecast.sources.files.import_take`); such a file is never
    written over: its take goes beside it (:func:`~facecast.sources.files.take_output`)."""
    from facecast.anim.edit import History
    from facecast.sources.files import import_take, take_output

    take = import_take(path)
    baked = bake(take, mapping, rig, fps, filter=filter)
    meta = {
        "rig": baked.rig.id,
        "mapping": baked.mapping,
        "made_by": "bake",
        "filter": None if filter is None else filter.__dict__,
    }
    kept = kept_layers(take, fps, baked.rig.channels)
    if kept:
        meta["layers"] = kept
    out = take.with_curves(set_from_curves(curves_from_baked(baked), fps, meta))
    History(output or take_output(path)).apply(out)  # undoable when it replaces a take
    return out


def baked_take(path: str | os.PathLike, fps: float = 30.0) -> Take:
    """The take a command that needs rig curves works on: a take as it is, any other frame file
    (a phone's take CSV, an ``.fsb``, ...) imported and baked in memory with the default mapping
    at ``fps`` (nothing is written)."""
    from facecast.sources.files import import_take

    take = import_take(path)
    if take.curves is not None or Path(path).suffix.lower() in (".fctake", ".journal"):
        return take
    baked = bake(take, DEFAULT_MAPPING, None, fps)
    meta = {"rig": baked.rig.id, "mapping": baked.mapping, "made_by": "bake (in memory)"}
    return take.with_curves(set_from_curves(curves_from_baked(baked), fps, meta))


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
class SimplifyReport:
    take: Take
    keys_before: int
    keys_after: int
    max_error: float
    path: Path


def simplify_take(
    path: str | os.PathLike,
    max_error: float,
    align: bool = False,
    output: str | os.PathLike | None = None,
) -> SimplifyReport:
    """Simplify a baked take's curves within ``max_error`` rig units (measured at every frame)."""
    from facecast.sources.files import take_output

    positive(max_error, "--max-error", TakeError)
    take = baked_take(path)
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first", file=os.fspath(path))
    output = output or take_output(path)  # never over a frame file or a journal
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
    from facecast.anim.edit import History

    target = History(output).apply(out)  # undoable
    return SimplifyReport(out, cs.keys, res.keys_after, res.worst(), target)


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
