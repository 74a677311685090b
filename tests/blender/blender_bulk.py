"""Run under the bpy wheel: bake a long take into the face board's action in bulk (the
extension's recording path), and optionally the same channels with per-frame keyframe_insert.

Input JSON: {"minutes": 10, "fps": 60, "insert_frames": 0}.
Output JSON: {"frames", "channels", "bulk_s", "keys", "check_max_diff", "insert_s", "insert_keys",
"agree_max_diff"} (the bulk and the keyframe_insert curves compared at 30 frames).
"""

import json
import sys
import time
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
from facecast_blender import animate, bridge, character

from facecast.anim.curves import LINEAR, Curve
from facecast.character.scene import board_scene
from facecast.rig.model import load_rig

data = json.load(sys.stdin)
bpy.ops.wm.read_factory_settings(use_empty=True)
rig = load_rig("mhx-panel")
board = board_scene(rig, (0.0, 0.0, 1.5), [(0.03, -0.08, 1.6), (-0.03, -0.08, 1.6)])
arm = character._armature(board, "board", bpy.context.scene.collection)
n = int(data["minutes"] * 60 * data["fps"])
rng = np.random.default_rng(0)
x = np.arange(n, dtype=np.float64)
channels = list(rig.channels)
values = np.cumsum(rng.normal(0, 0.002, (n, len(channels))), axis=0)
curves = {c: Curve(x, values[:, j], np.full(n, LINEAR, np.int8)) for j, c in enumerate(channels)}
t = time.perf_counter()
capture = animate.write_action(arm, curves, board.targets, "bulk")
bulk_s = time.perf_counter() - t
fcurves = bridge.fcurves_for(arm, capture.name)
keys = sum(len(fc.keyframe_points) for fc in fcurves)
probe = rng.integers(0, n, 20)
diff = 0.0
for fc in list(fcurves)[:10]:
    ch = next(
        c
        for c, tg in board.targets.items()
        if tg.data_path == fc.data_path and tg.index == fc.array_index
    )
    tg = board.targets[ch]
    got = np.array([fc.evaluate(float(f)) for f in probe])
    diff = max(diff, float(np.abs(got - values[probe, channels.index(ch)] * tg.scale).max()))
out = {
    "frames": n,
    "channels": len(channels),
    "bulk_s": bulk_s,
    "keys": keys,
    "check_max_diff": diff,
}
m = int(data.get("insert_frames", 0))
if m:
    arm.animation_data.action = None
    arm2 = character._armature(board, "board2", bpy.context.scene.collection)
    arm2.animation_data_create()
    paths = [(board.targets[c], j) for j, c in enumerate(channels)]
    t = time.perf_counter()
    for f in range(m):
        for tg, j in paths:
            if tg.kind == "property":
                arm2[tg.channel] = float(values[f, j])
                arm2.keyframe_insert(f'["{tg.channel}"]', frame=f)
            else:
                prop = arm2.path_resolve(tg.data_path)
                prop[tg.index] = float(values[f, j]) * tg.scale
                arm2.keyframe_insert(tg.data_path, index=tg.index, frame=f)
    out["insert_s"] = time.perf_counter() - t
    out["insert_frames"] = m
    inserted = {(fc.data_path, fc.array_index): fc for fc in bridge.fcurves_for(arm2)}
    out["insert_keys"] = sum(len(fc.keyframe_points) for fc in inserted.values())
    # both sides made the same animation: every channel, at frames inside the keyed minute
    frames = [float(f) for f in rng.integers(0, m, 30)]
    agree = 0.0
    for fc in fcurves:
        other = inserted[(fc.data_path, fc.array_index)]
        agree = max(agree, max(abs(fc.evaluate(f) - other.evaluate(f)) for f in frames))
    out["agree_max_diff"] = agree
print(json.dumps(out))
