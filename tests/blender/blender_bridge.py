"""Run under the bpy wheel: write facecast key arrays through the extension's bridge, evaluate.

Input JSON: {"curves": [{"x", "y", "interp", "left", "right", "auto", "frames"}]}.
Output JSON: {"values": [[...] per curve], "version": [...]}.
"""

import importlib.util
import json
import sys
from pathlib import Path

import bpy

root = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("bridge", root / "blender/facecast_blender/bridge.py")
bridge = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bridge)

data = json.load(sys.stdin)
obj = bpy.data.objects.new("probe", None)
bpy.context.scene.collection.objects.link(obj)
fcurves = bridge.fcurves_for(obj)
out = []
for n, c in enumerate(data["curves"]):
    obj[f"ch{n}"] = 0.0
    fc = bridge.write_curve(fcurves, f'["ch{n}"]', 0, c)
    out.append([fc.evaluate(f) for f in c["frames"]])
print(json.dumps({"values": out, "version": list(bpy.app.version)}))
