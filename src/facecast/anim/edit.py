"""Editing a take on the rig: keys, poses, punch-in, layers, undo.

A take's curves are its **capture layer** (what ``bake`` made; only a punch-in replaces parts of
it). Manual edits go to **offset layers** stacked on top: each layer holds curves of offsets per
channel (auto-clamped Bézier keys), can be muted or soloed, and the result is
``capture + Σ active layers`` — editing never destroys the capture. ``bake_down`` merges the
active layers into the capture. Layers are stored in the take (``meta["layers"]``: names, flags
and their few keys as numbers). Undo and redo keep whole-file snapshots beside the take
(``TAKE.history/``), so every operation, including a punch-in, can be undone.

Regions (for poses and punch-in) group rig channels by control name: brows, eyes, mouth, jaw,
head (:data:`REGIONS`).
"""

from __future__ import annotations

import difflib
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from facecast.anim.curves import BEZIER, LINEAR, Curve
from facecast.anim.insert import insert_curves
from facecast.anim.store import curves_from_set, sample, set_from_curves
from facecast.checks import finite, positive
from facecast.errors import TakeError
from facecast.takes import Take, load_take
from facecast.takes.curveset import CurveSet

__all__ = [
    "REGIONS",
    "History",
    "active_layers",
    "add_layer",
    "bake_down",
    "channel_limits",
    "check_value",
    "combined_curves",
    "delete_key",
    "insert_key",
    "insert_keys",
    "layer_curves",
    "layers",
    "move_key",
    "punch_in",
    "region_channels",
    "set_layer_flag",
    "set_pose",
    "unknown_channel",
]

REGIONS = {
    "brows": ("PBrows", "PBrow_"),
    "eyes": ("PUpLid_", "PLoLid_", "eye_", "PCheek_"),
    "mouth": ("PNose", "PUpLip", "PMouth", "PLoLip", "mouth_retraction"),
    "jaw": ("PJaw", "Jaw."),
    "head": ("head.",),
}


def region_channels(channels: Iterable[str], region: str | None) -> list[str]:
    """The rig channels of a region (all channels for None)."""
    channels = list(channels)
    if region is None:
        return channels
    if region not in REGIONS:
        raise TakeError(f"unknown region {region!r} (regions: {', '.join(REGIONS)})")
    return [c for c in channels if c.startswith(REGIONS[region])]


def _need_curves(take: Take) -> None:
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")


def layers(take: Take) -> list[dict]:
    """The offset layers: [{"name", "mute", "solo", "keys": {channel: [[frame, value], ...]}}]."""
    return [dict(lay) for lay in take.curves.meta.get("layers", [])] if take.curves else []


def _with_layers(take: Take, new_layers: list[dict]) -> Take:
    cs = take.curves
    return take.with_curves(CurveSet(**{**cs.__dict__, "meta": {**cs.meta, "layers": new_layers}}))


def _layer_curve(keys: list[list[float]]) -> Curve:
    keys = sorted(keys)
    x = np.array([k[0] for k in keys], dtype=np.float64)
    y = np.array([k[1] for k in keys], dtype=np.float64)
    return Curve(x, y, np.full(len(x), BEZIER, np.int8))


def layer_curves(layer: dict) -> dict[str, Curve]:
    """``{channel: offset Curve}`` of one layer (its keys, auto-clamped Bézier)."""
    return {ch: _layer_curve(ks) for ch, ks in layer.get("keys", {}).items() if ks}


def active_layers(take: Take) -> list[dict]:
    """The layers that count: the soloed ones if any is, else every one not muted."""
    return _active(layers(take))


def _active(lays: list[dict]) -> list[dict]:
    solo = [lay for lay in lays if lay.get("solo")]
    return solo if solo else [lay for lay in lays if not lay.get("mute")]


def combined_curves(take: Take) -> dict[str, Curve]:
    """Capture + active offset layers, as curves sampled at every frame of the take (or the
    capture's own curves when no layer is active)."""
    _need_curves(take)
    capture = curves_from_set(take.curves)
    active = [lay for lay in _active(layers(take)) if lay.get("keys")]
    if not active:
        return capture
    last = max(float(c.x[-1]) for c in capture.values() if len(c))
    frames = np.arange(0, np.floor(last) + 1)
    out = dict(capture)
    touched = {ch for lay in active for ch in lay["keys"]}
    for ch in touched:
        v = capture[ch].evaluate(frames)
        for lay in active:
            if ch in lay["keys"] and lay["keys"][ch]:
                v = v + _layer_curve(lay["keys"][ch]).evaluate(frames)
        out[ch] = Curve(frames, v, np.full(len(frames), LINEAR, np.int8))
    return out


def unknown_channel(channel: str, channels: Iterable[str]) -> TakeError:
    """The error for a channel name that is not one of ``channels``: the closest names first,
    then every valid one."""
    channels = list(channels)
    close = difflib.get_close_matches(channel, channels, n=3, cutoff=0.4)
    close += [c for c in channels if channel.lower() in c.lower() and c not in close][:3]
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    return TakeError(f"unknown rig channel {channel!r} ({hint}channels: {', '.join(channels)})")


def channel_limits(take: Take) -> dict[str, tuple[float, float]]:
    """``{channel: (min, max)}`` of the take's rig (the control's range; ±inf where unbounded);
    empty when the take's rig cannot be loaded (a rig file that has moved)."""
    from facecast.errors import FacecastError
    from facecast.rig import load_rig

    try:
        rig = load_rig(take.curves.meta.get("rig", "mhx-panel"))
    except FacecastError:
        return {}
    lo, hi = rig.limits
    return {c: (float(a), float(b)) for c, a, b in zip(rig.channels, lo, hi, strict=True)}


def _last_frame(take: Take) -> float:
    return float(take.curves.x.max()) if take.curves.keys else 0.0


def _check(take: Take, channel: str, frame: float) -> None:
    _need_curves(take)
    if channel not in take.curves.channels:
        raise unknown_channel(channel, take.curves.channels)
    last = _last_frame(take)
    if not 0 <= frame <= last:  # NaN fails this too
        raise TakeError(f"frame {frame:g} is outside the take (0 to {last:g})")


def check_value(
    take: Take, channel: str, value: float, what: str = "--value", limits: dict | None = None
) -> float:
    """``value`` if it is finite and within ``channel``'s range on the take's rig (``limits``:
    :func:`channel_limits`, computed when not given), else a TakeError naming the channel and its
    range."""
    finite(value, f"the value of {channel} ({what})", TakeError)
    limits = channel_limits(take) if limits is None else limits
    lo, hi = limits.get(channel, (-np.inf, np.inf))
    if not lo <= value <= hi:
        raise TakeError(f"{channel} = {value:g} is outside its range {lo:g} to {hi:g} ({what})")
    return float(value)


def _layer_index(lays: list[dict], name: str | None, create: bool = True) -> int:
    name = name or "edit"
    for i, lay in enumerate(lays):
        if lay["name"] == name:
            return i
    if not create:
        raise TakeError(f"no layer named {name!r}")
    lays.append({"name": name, "mute": False, "solo": False, "keys": {}})
    return len(lays) - 1


def add_layer(take: Take, name: str) -> Take:
    _need_curves(take)
    lays = layers(take)
    if any(lay["name"] == name for lay in lays):
        raise TakeError(f"a layer named {name!r} exists")
    _layer_index(lays, name)
    return _with_layers(take, lays)


def set_layer_flag(take: Take, name: str, flag: str, value: bool) -> Take:
    if flag not in ("mute", "solo"):
        raise TakeError(f"unknown layer flag {flag!r}")
    lays = layers(take)
    lays[_layer_index(lays, name, create=False)][flag] = value
    return _with_layers(take, lays)


def insert_key(
    take: Take,
    channel: str,
    frame: float,
    value: float,
    layer: str | None = None,
    falloff: float | None = None,
    until: float | None = None,
) -> Take:
    """Make ``channel`` equal ``value`` at ``frame`` by a key on an offset layer (created if need
    be); the capture stays as it was.

    Without ``falloff`` the layer key is the additive kind: a layer's offset curve runs through
    its keys and holds its end values, so a first key shifts the whole take. A **local fix**
    gives ``falloff`` (frames): the offset fades to 0 over that many frames on each side (zero
    keys at ``frame - falloff`` and at ``until + falloff``, unless the layer has a key there);
    with ``until`` the same offset is held from ``frame`` to ``until`` (falloff 1 by default).

    Raises
    ------
    TakeError
        An unknown channel (the valid ones listed), a frame outside the take, a value that is not
        finite or outside the control's range, a falloff that is not positive.
    """
    return insert_keys(take, {channel: value}, frame, layer, falloff, until)


def _value_at(take: Take, lays: list[dict], channels: Iterable[str], frame: float) -> dict:
    """``{channel: capture + active layers}`` at one ``frame`` (what ``combined_curves`` gives
    there), evaluating only those channels at that frame."""
    at = np.array([float(frame)])
    capture = curves_from_set(take.curves)
    active = [lay for lay in _active(lays) if lay.get("keys")]
    out = {}
    for ch in channels:
        v = float(capture[ch].evaluate(at)[0])
        for lay in active:
            if lay["keys"].get(ch):
                v += float(_layer_curve(lay["keys"][ch]).evaluate(at)[0])
        out[ch] = v
    return out


def insert_keys(
    take: Take,
    values: Mapping[str, float],
    frame: float,
    layer: str | None = None,
    falloff: float | None = None,
    until: float | None = None,
) -> Take:
    """:func:`insert_key` for several channels at one ``frame`` at once (a pose): every check
    first, then each channel's offset from one evaluation of the take at that frame."""
    _need_curves(take)
    limits = channel_limits(take)
    for channel, value in values.items():
        _check(take, channel, frame)
        check_value(take, channel, value, limits=limits)
    if until is not None:
        last = _last_frame(take)
        if not 0 <= until <= last:
            raise TakeError(f"frame {until:g} is outside the take (0 to {last:g})")
        if until < frame:
            raise TakeError(f"--until {until:g} is before --frame {frame:g}")
        falloff = 1.0 if falloff is None else falloff
    if falloff is not None:
        positive(falloff, "--falloff", TakeError)
    lays = layers(take)
    i = _layer_index(lays, layer)
    keys = dict(lays[i]["keys"])
    current = _value_at(take, lays, values, frame)
    ends = [float(frame)] if until is None else [float(frame), float(until)]
    last = _last_frame(take)
    for channel, value in values.items():
        own = (
            _layer_curve(keys[channel]).evaluate(np.array([ends[0]]))[0]
            if keys.get(channel)
            else 0.0
        )
        offset = float(own + value - current[channel])
        new = {x: offset for x in ends}
        if falloff is not None:
            have = {k[0] for k in keys.get(channel, [])}
            for x in (ends[0] - falloff, ends[-1] + falloff):
                if 0 <= x <= last and x not in have:
                    new[float(x)] = 0.0
        kept = [k for k in keys.get(channel, []) if k[0] not in new]
        keys[channel] = kept + [[x, float(v)] for x, v in sorted(new.items())]
    lays[i] = {**lays[i], "keys": keys}
    return _with_layers(take, lays)


def delete_key(take: Take, channel: str, frame: float, layer: str | None = None) -> Take:
    _check(take, channel, frame)
    lays = layers(take)
    i = _layer_index(lays, layer, create=False)
    keys = dict(lays[i]["keys"])
    before = keys.get(channel, [])
    after = [k for k in before if k[0] != frame]
    if len(after) == len(before):
        raise TakeError(f"no key of {channel!r} at frame {frame:g} on layer {lays[i]['name']!r}")
    keys[channel] = after
    lays[i] = {**lays[i], "keys": keys}
    return _with_layers(take, lays)


def move_key(take: Take, channel: str, frame: float, to: float, layer: str | None = None) -> Take:
    _check(take, channel, to)
    lays = layers(take)
    i = _layer_index(lays, layer, create=False)
    keys = dict(lays[i]["keys"])
    found = [k for k in keys.get(channel, []) if k[0] == frame]
    if not found:
        raise TakeError(f"no key of {channel!r} at frame {frame:g} on layer {lays[i]['name']!r}")
    keys[channel] = [k for k in keys[channel] if k[0] not in (frame, to)] + [
        [float(to), found[0][1]]
    ]
    lays[i] = {**lays[i], "keys": keys}
    return _with_layers(take, lays)


def set_pose(
    take: Take,
    frame: float,
    pose: Mapping[str, float] | None = None,
    region: str | None = None,
    from_frame: float | None = None,
    layer: str | None = None,
) -> Take:
    """Key a full or partial pose at ``frame``: given values, or the region's values copied from
    ``from_frame``."""
    _need_curves(take)
    if pose is None:
        if from_frame is None:
            raise TakeError("give the pose's values or a frame to copy it from")
        names = region_channels(take.curves.channels, region)
        cur = combined_curves(take)
        values = sample(cur, np.array([from_frame]), names)[0]
        limits = channel_limits(take)
        pose = {n: float(np.clip(v, *limits.get(n, (-np.inf, np.inf))))
                for n, v in zip(names, values.tolist(), strict=True)}  # fmt: skip
    elif region is not None:
        allowed = set(region_channels(take.curves.channels, region))
        pose = {k: v for k, v in pose.items() if k in allowed}
    return insert_keys(take, pose, frame, layer) if pose else take


def punch_in(
    take: Take,
    new: Take,
    start: int,
    end: int,
    region: str | None = None,
    blend: int = 5,
    source_offset: int = 0,
) -> Take:
    """Replace frames ``start``–``end`` of the capture by ``new`` (a baked take: a new capture or
    another take; its frame ``source_offset`` lands on ``start``), per region, with boundaries
    crossfaded over ``blend`` frames. Layers are kept."""
    _need_curves(take)
    _need_curves(new)
    last = float(take.curves.x.max())
    if not 0 <= start < end <= last:
        raise TakeError(f"range {start}-{end} is outside the take (0 to {last:g})")
    names = region_channels(take.curves.channels, region)
    piece = curves_from_set(new.curves)
    frames = np.arange(0, end - start + 1, dtype=np.float64)
    span = {
        n: Curve(
            frames, piece[n].evaluate(frames + source_offset), np.full(len(frames), LINEAR, np.int8)
        )
        for n in names
        if n in piece
    }
    clip = take.with_curves(set_from_curves(span, take.curves.fps, {}))
    capture_only = take.with_curves(
        set_from_curves(curves_from_set(take.curves), take.curves.fps, {})
    )
    merged = insert_curves(capture_only, clip, start, blend, names)
    meta = {**take.curves.meta, "punch_in": {"start": start, "end": end, "region": region}}
    cs = merged.curves
    return take.with_curves(CurveSet(**{**cs.__dict__, "meta": meta}))


def bake_down(take: Take) -> Take:
    """Merge the active layers into the capture and drop every layer."""
    merged = combined_curves(take)
    meta = {k: v for k, v in take.curves.meta.items() if k != "layers"}
    return take.with_curves(set_from_curves(merged, take.curves.fps, meta))


class History:
    """Undo/redo for a take file: a snapshot of the file before each operation
    (``TAKE.history/undo-N.fctake`` and ``redo-N.fctake``)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.folder = self.path.with_name(self.path.name + ".history")

    def _stack(self, kind: str) -> list[Path]:
        if not self.folder.is_dir():
            return []
        return sorted(self.folder.glob(f"{kind}-*.fctake"), key=lambda p: int(p.stem.split("-")[1]))

    def _push(self, kind: str, source: Path) -> None:
        self.folder.mkdir(exist_ok=True)
        stack = self._stack(kind)
        n = int(stack[-1].stem.split("-")[1]) + 1 if stack else 1
        shutil.copy2(source, self.folder / f"{kind}-{n}.fctake")

    def apply(self, take: Take, output: str | os.PathLike | None = None) -> Path:
        """Save an edited take: snapshot the current file (undo), clear redo, write atomically."""
        target = Path(output or self.path)
        if output is None and self.path.exists():
            self._push("undo", self.path)
            for p in self._stack("redo"):
                p.unlink()
        take.save(target)
        return target

    def undo(self) -> Path:
        stack = self._stack("undo")
        if not stack:
            raise TakeError("nothing to undo", file=str(self.path))
        self._push("redo", self.path)
        load_take(stack[-1])  # never restore a damaged snapshot
        os.replace(stack[-1], self.path)
        return self.path

    def redo(self) -> Path:
        stack = self._stack("redo")
        if not stack:
            raise TakeError("nothing to redo", file=str(self.path))
        self._push("undo", self.path)
        load_take(stack[-1])
        os.replace(stack[-1], self.path)
        return self.path
