"""Run under the bpy wheel: register and unregister the extension twice; report what is left.

Output JSON: {"after_register": {...}, "after_unregister": [{...}, {...}]}.
"""

import json
import sys
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
import facecast_blender


def snapshot() -> dict:
    types = sorted(
        n for n in dir(bpy.types) if n.startswith(("FACECAST_", "FacecastS", "FacecastC"))
    )
    return {
        "types": types,
        "scene_prop": hasattr(bpy.types.Scene, "facecast"),
        "operators": sorted(n for n in dir(bpy.ops.facecast))
        if hasattr(bpy.ops, "facecast")
        else [],
        "load_pre": [h.__name__ for h in bpy.app.handlers.load_pre],
        "timers": bpy.app.timers.is_registered(facecast_blender.runtime._tick),
        "runtime": sorted(facecast_blender.runtime._state),
    }


before = snapshot()
rounds = []
for _ in range(2):
    facecast_blender.register()
    reg = snapshot()
    bpy.context.scene.facecast.port = 0
    bpy.ops.facecast.live_start()  # a live session with its timer, torn down by unregister
    live = snapshot()
    facecast_blender.unregister()
    rounds.append({"registered": reg, "live": live, "after": snapshot()})
print(json.dumps({"before": before, "rounds": rounds}))
