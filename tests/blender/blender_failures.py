"""Run under the bpy wheel: how the extension fails. A user's error (a FacecastError: here a
Gesticon file that does not exist) is reported and the operator cancelled; a bug (any other
exception) is not swallowed: Blender raises it with its traceback.

Output JSON: {"user_error": {...}, "bug": {...}}."""

import json
import sys
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
import facecast_blender
from facecast_blender import ops

facecast_blender.register()
s = bpy.context.scene.facecast
out = {}
s.db_path = "/nonexistent/folder/library.sqlite"
try:
    out["user_error"] = {"result": sorted(bpy.ops.facecast.gesticon_search())}
except RuntimeError as e:  # background Blender turns an ERROR report into this exception
    out["user_error"] = {"raised": str(e)}


def broken(self, context):
    raise KeyError("a bug in the operator")


ops.FACECAST_OT_gesticon_search.run = broken
try:
    out["bug"] = {"result": sorted(bpy.ops.facecast.gesticon_search())}
except RuntimeError as e:
    out["bug"] = {"raised": str(e)}
facecast_blender.unregister()
print(json.dumps(out))
