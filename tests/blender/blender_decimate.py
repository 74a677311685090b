"""Run under the bpy wheel: Blender's own Graph Editor decimate (ERROR mode) on baked channels.

Input JSON: {"frames": [...], "values": [[...channel 0...], ...], "error": e}.
Output JSON: {"keys": [n per channel], "max_error": [measured per channel], "seconds": t}.
"""

import json
import sys
import time
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
import numpy as np
from facecast_blender import bridge

data = json.load(sys.stdin)
x = np.asarray(data["frames"], dtype=np.float32)
obj = bpy.data.objects.new("probe", None)
bpy.context.scene.collection.objects.link(obj)
curves = []
for c, values in enumerate(data["values"]):
    prop = f'["ch{c}"]'
    obj[f"ch{c}"] = 0.0
    obj.keyframe_insert(prop, frame=float(x[0]))
    fc = next(f for f in bridge.fcurves_for(obj) if f.data_path == prop)
    fc.keyframe_points.add(len(x) - 1)
    co = np.stack([x, np.asarray(values, dtype=np.float32)], axis=1).ravel()
    fc.keyframe_points.foreach_set("co", co)
    fc.update()
    curves.append(fc)
win = bpy.context.window_manager.windows[0]
area = win.screen.areas[0]
area.type = "GRAPH_EDITOR"
area.spaces[0].dopesheet.show_only_selected = False
region = next(r for r in area.regions if r.type == "WINDOW")
bpy.context.view_layer.objects.active = obj
obj.select_set(True)
for fc in curves:
    for kp in fc.keyframe_points:
        kp.select_control_point = True
t = time.perf_counter()
with bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region):
    bpy.ops.graph.decimate(mode="ERROR", remove_error_margin=float(data["error"]))
seconds = time.perf_counter() - t
keys, errors = [], []
for fc, values in zip(curves, data["values"], strict=True):
    keys.append(len(fc.keyframe_points))
    got = np.array([fc.evaluate(float(f)) for f in x])
    errors.append(float(np.abs(got - np.asarray(values)).max()))
print(json.dumps({"keys": keys, "max_error": errors, "seconds": seconds}))
