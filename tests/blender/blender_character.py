"""Run under the bpy wheel: build the character with its face board, put a take on it, read back
what Blender evaluates, save the scene and reopen it.

Input JSON: {"take": path, "frames": [...], "blend": path, "rig": id}.
Output JSON: {"version", "shape_names", "values": [[per shape] per frame], "reopened": {...},
"board": {...}, "eye": {...}}.
"""

import json
import sys
from pathlib import Path

import bpy

root = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(root / "blender"))

from facecast_blender import animate, bridge, character  # noqa: E402

from facecast.anim.edit import combined_curves  # noqa: E402
from facecast.character import FaceModel  # noqa: E402
from facecast.character.scene import character_scene  # noqa: E402
from facecast.rig.model import load_rig  # noqa: E402
from facecast.takes import load_take  # noqa: E402

data = json.load(sys.stdin)
bpy.ops.wm.read_factory_settings(use_empty=True)
desc = character_scene(FaceModel.load(), load_rig(data.get("rig", "mhx-panel")))
body, arm = character.build_character(desc)
take = load_take(data["take"])
capture, edit = animate.load_take(arm, combined_curves(take), desc.targets, "demo")


def shape_values(ob) -> list[list[float]]:
    out = []
    for f in data["frames"]:
        bpy.context.scene.frame_set(int(f))
        dg = bpy.context.evaluated_depsgraph_get()
        key = ob.data.shape_keys.evaluated_get(dg)
        out.append([key.key_blocks[s].value for s in desc.shapes])
    return out


values = shape_values(body)


def head_weight_errors(ob) -> dict:
    """Largest difference of the body's Neck and Root vertex weights from the core's neck
    weights (Root = 1 - Neck): the bulk weighting must be exact."""
    import numpy as np

    w = np.asarray(desc.head_weights, np.float64)
    got = {"Neck": np.zeros(len(w)), "Root": np.zeros(len(w))}
    names = {g.index: g.name for g in ob.vertex_groups}
    for v in ob.data.vertices:
        for g in v.groups:
            got[names[g.group]][v.index] = g.weight
    return {"neck": float(np.abs(got["Neck"] - w).max()),
            "root": float(np.abs(got["Root"] - (1 - w)).max())}  # fmt: skip


weights = head_weight_errors(body)
# the board's conventions: a control's local +x is world +X, local +z is world -Z
pb = arm.pose.bones[desc.rig.controls[0].name]
m = arm.data.bones[pb.name].matrix_local
board = {"x_axis": list(m.col[0][:3]), "z_axis": list(m.col[2][:3])}


def fcurve_count(action, ob) -> int:
    return len(bridge.fcurves_for_action(ob, action))


before = {"fcurves": fcurve_count(capture, arm), "tracks": len(arm.animation_data.nla_tracks)}
bpy.ops.wm.save_as_mainfile(filepath=data["blend"])
bpy.ops.wm.open_mainfile(filepath=data["blend"])
body2 = next(o for o in bpy.data.objects if o.get(character.TAG) == "body")
arm2 = next(o for o in bpy.data.objects if o.get(character.TAG) == "face-board")
strip = arm2.animation_data.nla_tracks[animate.CAPTURE_TRACK].strips[0]
reopened = {
    "fcurves": fcurve_count(strip.action, arm2),
    "tracks": len(arm2.animation_data.nla_tracks),
    "edit_action": arm2.animation_data.action.name if arm2.animation_data.action else None,
    "values": shape_values(body2),
}
# a hand key goes to the edit layer as an offset (Blender remaps it through the NLA stack): the
# board shows what the animator posed, the edit action stores the difference, the capture stays
scene = bpy.context.scene
scene.frame_set(30)
bpy.context.view_layer.update()
panel = desc.rig.controls[0].name
pb2 = arm2.pose.bones[panel]
cap_loc = pb2.location[2]
cap_quat = list(arm2.pose.bones["Neck"].rotation_quaternion)
pb2.location[2] = cap_loc + 0.05  # what the animator drags...
pb2.keyframe_insert("location", index=2, frame=30)  # ...and keys (on the edit action)
neck = arm2.pose.bones["Neck"]
neck.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
neck.keyframe_insert("rotation_quaternion", frame=30)
scene.frame_set(31)
scene.frame_set(30)
edit_layer = {
    "capture_z": cap_loc,
    "edited_z": pb2.location[2],
    "capture_quat": cap_quat,
    "edited_quat": list(neck.rotation_quaternion),
    "capture_keys_unchanged": fcurve_count(strip.action, arm2) == before["fcurves"],
    "stored_offset_z": next(
        fc.evaluate(30)
        for fc in bridge.fcurves_for_action(arm2, arm2.animation_data.action)
        if fc.data_path == f'pose.bones["{panel}"].location' and fc.array_index == 2
    ),
}
print(
    json.dumps(
        {
            "version": list(bpy.app.version),
            "shape_names": list(desc.shapes),
            "values": values,
            "before": before,
            "reopened": reopened,
            "board": board,
            "edit_layer": edit_layer,
            "head_weights": weights,
        }
    )
)
