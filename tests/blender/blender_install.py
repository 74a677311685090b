"""Run under the bpy wheel (with BLENDER_USER_RESOURCES pointing at a scratch folder): install
the extension zip as a user would, enable it, build the character with it, disable it.

Input JSON: {"zip": path, "absent": [module, …] (made unimportable, as in a user's Blender),
"video": path (render a few frames there)}. Output JSON: {"installed", "module", "operators",
"shape_keys", …}.
"""

import importlib
import json
import sys

import bpy

addon_utils = importlib.import_module("addon_utils")  # Blender's, importable once bpy is

data = json.load(sys.stdin)


class _Absent:
    """What a user's Blender does not have (this test environment has it for other tests)."""

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in data.get("absent", ()):
            raise ImportError(f"{name} is not in a user's Blender")
        return None


sys.meta_path.insert(0, _Absent())
for name in [m for m in sys.modules if m.split(".")[0] in data.get("absent", ())]:
    del sys.modules[name]
# forget any facecast of the test environment: the extension must bring its own (bundled wheels)
sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__.lower()]
sys.path[:] = [p for p in sys.path if not p.endswith("/src")]
for name in [m for m in sys.modules if m == "facecast" or m.startswith("facecast.")]:
    del sys.modules[name]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.extensions.package_install_files(
    filepath=data["zip"], repo="user_default", enable_on_install=True
)
module = "bl_ext.user_default.facecast"
enabled = [m.module for m in bpy.context.preferences.addons]
out = {"installed": sorted(result), "enabled": module in enabled}
if module not in enabled:
    addon_utils.enable(module, default_set=True)
    out["enabled_after_retry"] = module in [m.module for m in bpy.context.preferences.addons]
out["operators"] = sorted(dir(bpy.ops.facecast)) if hasattr(bpy.ops, "facecast") else []
if out["operators"]:
    bpy.ops.facecast.build_character()
    s = bpy.context.scene.facecast
    out["shape_keys"] = len(s.body.data.shape_keys.key_blocks)
    import facecast

    out["core_from"] = facecast.__file__
    from facecast.character import load_assets

    ext = sys.modules[module]
    out["assets"] = load_assets(ext.ops.assets_path()).source.kind
    if data.get("video"):  # a few frames through the Render operator: Blender's own FFmpeg
        sc = bpy.context.scene
        sc.frame_start, sc.frame_end = 1, 6
        sc.render.resolution_x, sc.render.resolution_y = 64, 48
        s.render_path = data["video"]
        out["render"] = sorted(bpy.ops.facecast.render())
        from facecast.retarget.solve import set_row  # the calibration's solver: no SciPy  # noqa: F401

    out["absent_loaded"] = sorted(
        m for m in sys.modules if m.split(".")[0] in data.get("absent", ())
    )
addon_utils.disable(module)
out["after_disable"] = hasattr(bpy.types.Scene, "facecast")
print(json.dumps(out))
