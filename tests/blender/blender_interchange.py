"""Read back what ``facecast blend`` and ``facecast export X.fbx|X.glb`` wrote (run under bpy).

In: ``{"blend": path, "fbx": path, "glb": path, "frames": [...]}``. Out: the .blend's NLA tracks
and actions with their key counts, the scene's timecode properties and the board's channel values
at the frames; the FBX and the glb each re-imported by Blender's own importer into an empty scene:
every shape key's value at the frames (the glb's at 30 frames/s), the objects' or the scene's
timecode, the neck bone's rotation angle at the frames."""

import json
import sys

import bpy
from facecast_blender import animate, bridge

job = json.load(sys.stdin)
frames = [int(f) for f in job["frames"]]
out = {}


def keys_per_path(id_data, action) -> dict:
    return {
        f"{fc.data_path}[{fc.array_index}]": len(fc.keyframe_points)
        for fc in bridge.fcurves_for_action(id_data, action)
    }


bpy.ops.wm.open_mainfile(filepath=job["blend"])
scene = bpy.context.scene
board = next(o for o in bpy.data.objects if o.get("facecast") == "face-board")
adt = board.animation_data
tracks = {}
for t in adt.nla_tracks:
    strip = t.strips[0]
    tracks[t.name] = {"mute": t.mute, "blend": strip.blend_type, "action": strip.action.name,
                      "keys": keys_per_path(board, strip.action)}  # fmt: skip
values = {}
for f in frames:
    scene.frame_set(f)
    values[str(f)] = animate.read_pose(board)
out["blend"] = {
    "tracks": tracks,
    "edit_action": adt.action.name if adt.action else None,
    "edit_keys": keys_per_path(board, adt.action) if adt.action else {},
    "edit_blend": adt.action_blend_type,
    "timecode": scene.get("facecast_timecode"),
    "timecode_fps": scene.get("facecast_timecode_fps"),
    "targets": {ch: [t.data_path, t.index] for ch, t in animate.board_targets(board).items()},
    "values": values,
}

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.fbx(filepath=job["fbx"], anim_offset=0.0)  # FBX time 0 is frame 0
scene = bpy.context.scene
meshes = [o for o in scene.objects if o.type == "MESH" and o.data.shape_keys]
body = max(meshes, key=lambda o: len(o.data.shape_keys.key_blocks))
shapes = {}
for f in frames:
    scene.frame_set(f)
    shapes[str(f)] = {kb.name: kb.value for kb in body.data.shape_keys.key_blocks[1:]}
out["fbx"] = {
    "objects": sorted(o.name for o in scene.objects),
    "shapes": shapes,
    "timecode": {o.name: o.get("facecast_timecode") for o in scene.objects},
    "armatures": [o.name for o in scene.objects if o.type == "ARMATURE"],
}

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30  # the take's rate: the importer turns seconds into frames at this rate
bpy.ops.import_scene.gltf(filepath=job["glb"])
meshes = [o for o in scene.objects if o.type == "MESH" and o.data.shape_keys]
arm = next(o for o in scene.objects if o.type == "ARMATURE")
shapes, angles = {}, {}
for f in frames:
    scene.frame_set(f)
    shapes[str(f)] = {kb.name: kb.value for kb in meshes[0].data.shape_keys.key_blocks[1:]}
    q = arm.pose.bones["neck"].matrix_basis.to_quaternion()
    angles[str(f)] = q.angle
extras = scene.get("facecast")
out["glb"] = {
    "shapes": shapes,
    "neck_angle": angles,
    "timecode": extras.get("timecode") if extras else None,
    "eyes_parent": sorted(o.parent_bone for o in scene.objects if o.name.startswith("eye_")),
    "first_frame": scene.frame_start,
}
print(json.dumps(out))
