"""FBX and USD through Blender's own exporters (``facecast export TAKE -o X.fbx|X.usd|X.usdc``).

Neither format carries Blender's drivers, so before exporting, the face board's drivers are
**baked**: the scene is stepped through every frame, each shape key's driven value is read and
written back as one linear key per frame (:func:`bake_shape_keys`), and the drivers are removed.
Bones (the board's controls, the neck, head and eyes) are sampled by the exporters themselves.
The take's start timecode travels as custom properties of the body and the board
(``facecast_timecode``, ``facecast_timecode_fps``): FBX user properties and USD
``userProperties``. Files are written to a hidden part file beside the target, then renamed.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

from facecast.errors import FacecastError

from . import animate

FORMATS = {".fbx": "fbx", ".usd": "usd", ".usdc": "usd", ".usda": "usd"}
TIMECODE = "facecast_timecode"
TIMECODE_FPS = "facecast_timecode_fps"


def bake_shape_keys(scene, obs) -> int:
    """Key every shape key of the meshes ``obs`` with its value at each frame of ``scene`` (as the
    drivers make it), then drop those drivers. Returns how many shape keys were keyed."""
    meshes = [ob for ob in obs if ob.type == "MESH" and ob.data.shape_keys]
    frames = np.arange(scene.frame_start, scene.frame_end + 1)
    names = {ob.name: [kb.name for kb in ob.data.shape_keys.key_blocks[1:]] for ob in meshes}
    values = {ob.name: np.zeros((len(frames), len(names[ob.name])), np.float64) for ob in meshes}
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        dg = bpy.context.evaluated_depsgraph_get()
        for ob in meshes:
            key = ob.data.shape_keys.evaluated_get(dg)
            values[ob.name][i] = [key.key_blocks[n].value for n in names[ob.name]]
    total = 0
    for ob in meshes:
        total += animate.key_shapes_directly(ob, frames, values[ob.name], names[ob.name], "baked")
    scene.frame_set(scene.frame_start)
    return total


def export(scene, body, board, path: str | Path, timecode: dict | None) -> dict:
    """Write ``path`` (.fbx, .usd, .usdc or .usda) from the scene: the character with its shape
    keys and face board, the take's animation baked per frame, the timecode as properties."""
    path = Path(path)
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise FacecastError(f"{path}: unknown interchange format {path.suffix!r}")
    if not path.parent.is_dir():
        raise FacecastError(f"{path}: the output folder does not exist")
    keyed = bake_shape_keys(scene, list(scene.objects))
    if timecode is not None:
        for ob in (body, board):
            ob[TIMECODE] = timecode["start"]
            ob[TIMECODE_FPS] = float(timecode["fps"])
    part = path.with_name(f".{path.stem}.part{path.suffix}")
    if kind == "fbx":
        bpy.ops.export_scene.fbx(
            filepath=str(part),
            object_types={"ARMATURE", "MESH"},
            use_custom_props=True,
            add_leaf_bones=False,  # Unity, Unreal and Maya need no leaf bones
            bake_anim=True,
            bake_anim_use_all_actions=False,
            bake_anim_use_nla_strips=False,
            bake_anim_simplify_factor=0.0,  # every frame as it is
            bake_anim_step=1.0,
            apply_scale_options="FBX_SCALE_ALL",
            mesh_smooth_type="FACE",  # smoothing groups, or Unity and Maya warn
        )
    else:
        options = {
            "filepath": str(part),
            "export_animation": True,
            "export_shapekeys": True,
            "export_armatures": True,
            "export_materials": True,
            "export_custom_properties": True,
            "convert_world_material": False,  # no dome light texture beside the file
        }
        props = bpy.ops.wm.usd_export.get_rna_type().properties.keys()
        bpy.ops.wm.usd_export(**{k: v for k, v in options.items() if k in props})
    part.replace(path)
    return {"export": str(path), "shape_keys_baked": keyed}
