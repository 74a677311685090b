"""A take's rig curves onto the face board, as a capture layer and an edit layer.

The capture is one action on an NLA track (``facecast capture``), written in bulk through
:mod:`.bridge`; on top, the armature's active action (``facecast edit``) blends with *Combine*
(locations and Euler angles add, quaternions multiply), so keys set by hand are offsets to the
capture and never change it — the core's layer model
(``facecast.anim.edit``). Baking the edit layer down is the core's job (``facecast edit
bake-down``) or Blender's own NLA bake.
"""

from __future__ import annotations

from functools import lru_cache

import bpy
import numpy as np

from facecast.errors import FacecastError

from . import bridge

CAPTURE_TRACK = "facecast capture"
LAYER_TRACK = "facecast layer "  # + the layer's name: one NLA track per offset layer
EDIT_SUFFIX = " edit"
EDIT_LAYER = "edit"  # the core's default layer, which becomes the board's edit action


@lru_cache(maxsize=8)
def targets_for(rig_id: str) -> dict:
    """Where each channel of rig ``rig_id`` lives on a facecast face board (from the core)."""
    from facecast.character.scene import channel_targets
    from facecast.rig.model import load_rig

    return channel_targets(load_rig(rig_id))


def board_targets(board) -> dict:
    return targets_for(board.get("facecast_rig", "mhx-panel"))


def apply_pose(board, values: dict) -> None:
    """Pose the board with ``{rig channel: value}`` (the live preview; no keys are set)."""
    targets = board_targets(board)
    for channel, value in values.items():
        t = targets.get(channel)
        if t is None:
            continue
        if t.kind == "property":
            board[channel] = float(value)
        else:
            board.path_resolve(t.data_path)[t.index] = float(value) * t.scale


def read_pose(board) -> dict:
    """``{rig channel: value}`` of the board's current pose (for calibration rows)."""
    out = {}
    for channel, t in board_targets(board).items():
        if t.kind == "property":
            out[channel] = float(board.get(channel, 0.0))
        else:
            out[channel] = float(board.path_resolve(t.data_path)[t.index]) / t.scale
    return out


def _scaled(curve, scale: float) -> dict:
    left = np.array(curve.left, np.float64)
    right = np.array(curve.right, np.float64)
    left[:, 1] *= scale
    right[:, 1] *= scale
    return {
        "x": curve.x,
        "y": np.asarray(curve.y) * scale,
        "interp": curve.interp,
        "left": left,
        "right": right,
        "auto": curve.auto,
    }


def write_action(arm_ob, curves: dict, targets: dict, name: str):
    """Write ``{rig channel: Curve}`` into a new action on ``arm_ob`` (made its active action);
    returns the action. Channels with no target (another rig's) are skipped."""
    adt = arm_ob.animation_data or arm_ob.animation_data_create()
    adt.action = bpy.data.actions.new(name)
    fcurves = bridge.fcurves_for(arm_ob, name)
    for channel, curve in curves.items():
        t = targets.get(channel)
        if t is None:
            continue
        bridge.write_curve(fcurves, t.data_path, t.index, _scaled(curve, t.scale))
    return adt.action


def load_take(arm_ob, curves: dict, targets: dict, take_name: str = "take"):
    """Put a take on the armature: capture action on its NLA track, an empty edit action on top
    (blend *Combine*). Returns ``(capture action, edit action)``."""
    adt = arm_ob.animation_data or arm_ob.animation_data_create()
    for track in list(adt.nla_tracks):
        if track.name == CAPTURE_TRACK or track.name.startswith(LAYER_TRACK):
            adt.nla_tracks.remove(track)
    keep = adt.action if adt.action and adt.action.name.endswith(EDIT_SUFFIX) else None
    capture = write_action(arm_ob, curves, targets, f"{take_name} capture")
    slot = getattr(adt, "action_slot", None)
    adt.action = None
    track = adt.nla_tracks.new()
    track.name = CAPTURE_TRACK
    start = int(min((c.x[0] for c in curves.values() if len(c)), default=0))
    strip = track.strips.new(f"{take_name} capture", start, capture)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    strip.blend_type = "REPLACE"
    edit = keep or bpy.data.actions.new(f"{take_name}{EDIT_SUFFIX}")
    adt.action = edit
    bridge.fcurves_for(arm_ob, edit.name)  # give the edit action its slot (kept edits stay)
    adt.action_blend_type = "COMBINE"  # offsets: add locations, multiply quaternions
    return capture, edit


def put_layers(arm_ob, take, targets: dict, take_name: str, edit_action) -> dict:
    """The take's offset layers on the board, never merged into the capture: the ``edit`` layer's
    keys in the edit action (where keys set by hand go), every other layer in an action of its
    own on an NLA track ``facecast layer NAME`` above the capture, blend *Combine*, muted when the
    core would not count it (muted, or another layer soloed). Returns ``{layer: action name}``."""
    from facecast.anim.edit import active_layers, layer_curves, layers

    adt = arm_ob.animation_data
    active = {lay["name"] for lay in active_layers(take)}
    out = {}
    for lay in layers(take):
        curves = layer_curves(lay)
        if lay["name"] == EDIT_LAYER and EDIT_LAYER in active:
            fcurves = bridge.fcurves_for(arm_ob, edit_action.name)
            for channel, curve in curves.items():
                t = targets.get(channel)
                if t is not None:
                    bridge.write_curve(fcurves, t.data_path, t.index, _scaled(curve, t.scale))
            out[lay["name"]] = edit_action.name
            continue
        adt.action = None  # write the layer's action, then move it onto its track
        action = write_action(arm_ob, curves, targets, f"{take_name} {lay['name']}")
        slot = getattr(adt, "action_slot", None)
        adt.action = None
        track = adt.nla_tracks.new()
        track.name = LAYER_TRACK + lay["name"]
        start = int(min((c.x[0] for c in curves.values()), default=0))
        strip = track.strips.new(action.name, start, action)
        if slot is not None and hasattr(strip, "action_slot"):
            strip.action_slot = slot
        strip.blend_type = "COMBINE"
        strip.extrapolation = "HOLD"  # a layer's offsets hold their end values, as in the core
        track.mute = lay["name"] not in active
        out[lay["name"]] = action.name
    adt.action = edit_action
    bridge.fcurves_for(arm_ob, edit_action.name)
    adt.action_blend_type = "COMBINE"
    return out


def gaze_curves(curves: dict) -> tuple[dict, dict]:
    """Curves and targets for the ``Gaze`` bone's location (the gaze-target mode) from the eye
    channels of ``curves``: one linear key per frame where the eyes look (see
    ``facecast.character.scene.gaze_target``); empty when the take has no eye curves."""
    from facecast.anim.curves import Curve
    from facecast.character.scene import GAZE_BONE, ChannelTarget, gaze_target

    names = ["eye_L.pitch", "eye_L.yaw", "eye_R.pitch", "eye_R.yaw"]
    have = [c for c in names if c in curves and len(curves[c])]
    if not have:
        return {}, {}
    lo = min(curves[c].x[0] for c in have)
    hi = max(curves[c].x[-1] for c in have)
    x = np.arange(np.floor(lo), np.ceil(hi) + 1, dtype=np.float64)
    eyes = np.stack([curves[c].evaluate(x) if c in have else np.zeros(len(x)) for c in names], 1)
    loc = gaze_target(eyes)
    out, tg = {}, {}
    for i, axis in enumerate("xyz"):
        ch = f"{GAZE_BONE}.loc_{axis}"
        out[ch] = Curve(x, loc[:, i], interp=np.ones(len(x), np.int8))
        tg[ch] = ChannelTarget(ch, "bone", GAZE_BONE, f'pose.bones["{GAZE_BONE}"].location', i)
    return out, tg


def put_take(scene, board, take, name: str, gaze: str = "rotation") -> None:
    """Put a baked take on ``board`` — its capture on the capture track, each offset layer on
    the edit action or a layer track (:func:`put_layers`) — and fit ``scene``'s frame range and
    rate to it. With ``gaze="target"`` the eyes aim at a ``Gaze`` bone keyed from the take's eye
    angles (layers included; the MHX rig's mode) instead of turning by them. The take's start
    timecode, if it has one, is kept on the scene (``facecast_timecode``,
    ``facecast_timecode_fps``). Raises FacecastError for a take without curves or an unknown gaze
    mode."""
    from facecast.anim.edit import combined_curves
    from facecast.anim.store import curves_from_set

    if take.curves is None:
        raise FacecastError(f"{name}: the take has no curves yet: run facecast bake first")
    if gaze not in ("rotation", "target"):
        raise FacecastError(f"gaze must be rotation or target, not {gaze!r}")
    curves = curves_from_set(take.curves)
    targets = board_targets(board)
    if gaze == "target":
        from . import character

        character.add_gaze_target(board)
        extra, extra_targets = gaze_curves(combined_curves(take))
        curves = {**curves, **extra}
        targets = {**targets, **extra_targets}
    _, edit = load_take(board, curves, targets, name)
    put_layers(board, take, targets, name, edit)
    scene.frame_start = 0
    scene.frame_end = int(max((c.x[-1] for c in curves.values() if len(c)), default=1))
    scene.render.fps = round(take.curves.fps)
    if take.timecode is not None:
        scene["facecast_timecode"] = take.timecode["start"]
        scene["facecast_timecode_fps"] = take.timecode["fps"]


def key_shapes_directly(body, frames, values, names, take_name: str = "take") -> int:
    """Key ``body``'s shape keys named in ``names`` straight from ``values`` (K, C) at
    ``frames`` (linear keys, one per frame) and remove every board driver of its shapes (a
    shape not in ``names``, such as the mouth-retraction unit, rests at 0): the tracker's
    weights on the face with no mapping or rig between. Returns how many shape keys were
    keyed."""
    keys = body.data.shape_keys
    adt = keys.animation_data or keys.animation_data_create()
    keyed = [(i, n) for i, n in enumerate(names) if n in keys.key_blocks]
    for fc in list(adt.drivers):
        adt.drivers.remove(fc)
    for kb in keys.key_blocks[1:]:
        kb.value = 0.0
    fcurves = bridge.fcurves_for(keys, f"{take_name} direct")
    x = np.asarray(frames, np.float64)
    for i, name in keyed:
        y = np.asarray(values[:, i], np.float64)
        co = np.stack([x, y], axis=1)
        bridge.write_curve(
            fcurves, f'key_blocks["{name}"].value', 0,
            {"x": x, "y": y, "interp": np.ones(len(x), np.int8), "left": co, "right": co,
             "auto": np.zeros(len(x), bool)},
        )  # fmt: skip
    return len(keyed)


def rest_pose(board) -> dict:
    """The board's pose before any take: its rig channels and every pose bone's transform."""
    bones = {
        pb.name: (tuple(pb.location), tuple(pb.rotation_quaternion), tuple(pb.rotation_euler),
                  tuple(pb.scale))
        for pb in board.pose.bones
    }  # fmt: skip
    return {"channels": read_pose(board), "bones": bones}


def clear_take(board, body, rest: dict) -> None:
    """Remove a take from the scene (the board's actions and layer tracks, the shapes' direct
    keys) and put the rest pose back, ready for the next take (a batch's render task)."""
    for owner in (board, body.data.shape_keys):
        adt = owner.animation_data if owner is not None else None
        if adt is not None:  # its action and tracks; its drivers (the board's) stay
            adt.action = None
            for track in list(adt.nla_tracks):
                adt.nla_tracks.remove(track)
    for action in list(bpy.data.actions):
        bpy.data.actions.remove(action)
    for name, (loc, quat, euler, scale) in rest["bones"].items():
        pb = board.pose.bones.get(name)
        if pb is not None:
            pb.location, pb.rotation_quaternion = loc, quat
            pb.rotation_euler, pb.scale = euler, scale
    apply_pose(board, rest["channels"])
