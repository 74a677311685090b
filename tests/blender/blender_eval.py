"""Run under the bpy wheel: build F-curves from JSON on stdin, print Blender's handles and values.

Input: {"curves": [{"x": [...], "y": [...], "interp": "BEZIER"|..., "frames": [...]}]}.
Output: {"curves": [{"left": [[x, y]...], "right": [...], "values": [...]}]}.
"""

import json
import sys
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
from facecast_blender import bridge

data = json.load(sys.stdin)
out = []
obj = bpy.data.objects.new("probe", None)
bpy.context.scene.collection.objects.link(obj)
for spec in data["curves"]:
    obj.animation_data_clear()
    for x, y in zip(spec["x"], spec["y"], strict=True):
        obj.location[0] = y
        obj.keyframe_insert("location", index=0, frame=x)
    fc = next(
        f for f in bridge.fcurves_for(obj) if f.data_path == "location" and f.array_index == 0
    )
    fc.auto_smoothing = spec.get("smoothing", "NONE")
    for kp in fc.keyframe_points:
        kp.interpolation = spec.get("interp", "BEZIER")
        kp.handle_left_type = kp.handle_right_type = "AUTO_CLAMPED"
    fc.update()
    out.append(
        {
            "left": [list(kp.handle_left) for kp in fc.keyframe_points],
            "right": [list(kp.handle_right) for kp in fc.keyframe_points],
            "values": [fc.evaluate(f) for f in spec["frames"]],
        }
    )
print(json.dumps({"curves": out, "version": list(bpy.app.version)}))
