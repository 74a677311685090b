"""The one bridge between facecast's arrays and Blender's data (CONVENTIONS rule 6).

Only this module moves arrays in and out of Blender, in bulk: ``keyframe_points.add(n)`` and
``foreach_set`` — never ``keyframe_insert`` per frame per channel. It works on Blender 4.2 to 5.x:
from 4.4 the F-curves of an ID live in the channelbag of its action slot (5.0 removed
``Action.fcurves``); before 4.4 they are ``action.fcurves``.

Tested headless with the bpy 4.5 and 5.0 wheels (``tests/blender/``).
"""

from __future__ import annotations

import bpy
import numpy as np

#: Blender's interpolation names, indexed by facecast's codes (``facecast.anim.curves``:
#: CONSTANT 0, LINEAR 1, BEZIER 2). The core is not importable here, so the order is restated.
INTERPOLATION = ("CONSTANT", "LINEAR", "BEZIER")


def _channelbag_fcurves(id_data, action):
    """The F-curve collection for ``id_data``'s slot in ``action`` (4.4+), or ``action.fcurves``."""
    slots = getattr(action, "slots", None)
    if slots is None:  # Blender 4.2/4.3
        return action.fcurves
    adt = id_data.animation_data
    slot = adt.action_slot
    if slot is None:
        slot = slots.new(id_type=id_data.id_type, name=id_data.name)
        adt.action_slot = slot
    if not action.layers:
        layer = action.layers.new("Layer")
        layer.strips.new(type="KEYFRAME")
    strip = action.layers[0].strips[0]
    return strip.channelbag(slot, ensure=True).fcurves


def fcurves_for(id_data, action_name: str = "facecast"):
    """The F-curves of ``id_data``'s action (created if needed), on any supported Blender."""
    adt = id_data.animation_data or id_data.animation_data_create()
    if adt.action is None:
        adt.action = bpy.data.actions.new(action_name)
    return _channelbag_fcurves(id_data, adt.action)


def write_curve(fcurves, data_path: str, index: int, keys: dict) -> object:
    """Replace one F-curve by facecast keys (``x, y, interp, left, right, auto`` arrays), in bulk.

    Auto-clamped keys get handle type ``AUTO_CLAMPED`` and the curve ``auto_smoothing = 'NONE'``,
    the rule facecast computes, so Blender shows exactly facecast's curve.
    """
    fc = fcurves.find(data_path, index=index)
    if fc is not None:
        fcurves.remove(fc)
    fc = fcurves.new(data_path, index=index)
    fc.auto_smoothing = "NONE"
    x = np.asarray(keys["x"], dtype=np.float32)
    n = len(x)
    kp = fc.keyframe_points
    kp.add(n)
    kp.foreach_set("co", np.stack([x, np.asarray(keys["y"], np.float32)], axis=1).ravel())
    kp.foreach_set("handle_left", np.asarray(keys["left"], np.float32).ravel())
    kp.foreach_set("handle_right", np.asarray(keys["right"], np.float32).ravel())
    interp_enum = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
    htype_enum = bpy.types.Keyframe.bl_rna.properties["handle_left_type"].enum_items
    codes = np.array([interp_enum[name].value for name in INTERPOLATION], np.int32)
    kp.foreach_set("interpolation", codes[np.asarray(keys["interp"], np.intp)])
    auto = np.asarray(keys["auto"], bool)
    htype = np.where(auto, htype_enum["AUTO_CLAMPED"].value, htype_enum["FREE"].value).astype(
        np.int32
    )
    kp.foreach_set("handle_left_type", htype)
    kp.foreach_set("handle_right_type", htype)
    fc.update()
    return fc


def fcurves_for_action(id_data, action) -> list:
    """Every F-curve of ``action`` (all slots on 4.4+; ``action.fcurves`` before)."""
    if getattr(action, "slots", None) is None:  # Blender 4.2/4.3
        return list(action.fcurves)
    out = []
    for layer in action.layers:
        for strip in layer.strips:
            for slot in action.slots:
                bag = strip.channelbag(slot)
                if bag is not None:
                    out.extend(bag.fcurves)
    return out
