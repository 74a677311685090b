"""Build the character and its face board in the scene from the core's scene description
(``facecast.character.scene``): meshes, shape keys, armature, constraints and drivers, all in bulk
(``foreach_set``). Nothing here computes anything the core does not already describe."""

from __future__ import annotations

import dataclasses

import bpy
import numpy as np

from facecast.errors import FacecastError

#: Custom property marking what facecast built, so it can be found (and removed) again.
TAG = "facecast"
#: Custom property of the armature naming its rig (``facecast.rig`` id or file).
RIG_KEY = "facecast_rig"


def _mesh(name: str, vertices, loops, loop_start, loop_total) -> bpy.types.Mesh:
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(vertices))
    me.vertices.foreach_set("co", np.asarray(vertices, np.float32).ravel())
    me.loops.add(len(loops))
    me.loops.foreach_set("vertex_index", np.asarray(loops, np.int32))
    me.polygons.add(len(loop_start))
    me.polygons.foreach_set("loop_start", np.asarray(loop_start, np.int32))
    me.polygons.foreach_set("loop_total", np.asarray(loop_total, np.int32))
    me.update(calc_edges=True)
    me.validate(clean_customdata=False)
    me.polygons.foreach_set("use_smooth", np.ones(len(loop_start), bool))
    return me


COLOUR = "facecast_colour"
#: The colours EEVEE's and Cycles' material reads, where they differ from Workbench's
#: (``CharacterScene.lit_colours``).
LIT_COLOUR = "facecast_lit_colour"
#: Custom properties of the body: where the mouth light goes (head space) and the bone it
#: follows (``CharacterScene.mouth_light``; :func:`facecast_blender.render.frame_face`).
MOUTH_LIGHT_KEY = "facecast_mouth_light"
HEAD_BONE_KEY = "facecast_head_bone"


def paint(ob, colours, name: str, surface: dict | None = None, lit_colours=None) -> None:
    """Give ``ob`` its per-vertex colours (linear RGBA) as the active colour attribute, which
    Workbench shows (colour type *Attribute*), and a material that renders them in EEVEE and
    Cycles (Color Attribute → Principled BSDF base colour) with the ``surface`` settings
    (Principled inputs by name, MPFB2's: ``CharacterScene.materials``); the material reads
    ``lit_colours`` instead where they are given (a second attribute)."""
    me = ob.data
    attr = me.color_attributes.new(COLOUR, "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", np.asarray(colours, np.float32).ravel())
    read = COLOUR
    if lit_colours is not None:
        lit = me.color_attributes.new(LIT_COLOUR, "FLOAT_COLOR", "POINT")
        lit.data.foreach_set("color", np.asarray(lit_colours, np.float32).ravel())
        read = LIT_COLOUR
    me.color_attributes.active_color = me.color_attributes[COLOUR]
    if hasattr(me.color_attributes, "render_color_index"):
        me.color_attributes.render_color_index = me.color_attributes.active_color_index
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    col = nodes.new("ShaderNodeVertexColor")
    col.layer_name = read
    mat.node_tree.links.new(col.outputs["Color"], bsdf.inputs["Base Color"])
    for socket, value in (surface or {}).items():
        if socket in bsdf.inputs:  # 4.0's Principled BSDF names (Coat Weight …); older lack some
            bsdf.inputs[socket].default_value = value
    mat.diffuse_color = (*np.asarray(colours, np.float32)[:, :3].mean(axis=0), 1.0)
    me.materials.append(mat)


def _armature(scene_desc, name: str, collection) -> bpy.types.Object:
    arm = bpy.data.armatures.new(name)
    ob = bpy.data.objects.new(name, arm)
    ob[TAG] = "face-board"
    ob[RIG_KEY] = scene_desc.rig.id
    collection.objects.link(ob)
    view = bpy.context.view_layer
    view.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    edit = arm.edit_bones
    for spec in scene_desc.bones:
        eb = edit.new(spec.name)
        eb.head, eb.tail, eb.roll = spec.head, spec.tail, spec.roll
        eb.use_deform = spec.deform
    for spec in scene_desc.bones:
        if spec.parent:
            edit[spec.name].parent = edit[spec.parent]
    root = edit.new("Root")  # holds what the neck does not move (the armature normalises weights)
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.1, 0.0)
    root.use_deform = True
    bpy.ops.object.mode_set(mode="OBJECT")
    for spec in scene_desc.bones:
        pb = ob.pose.bones[spec.name]
        pb.rotation_mode = spec.rotation_mode
        if spec.limits:
            c = pb.constraints.new("LIMIT_LOCATION")
            c.owner_space = "LOCAL"
            c.use_transform_limit = True
            for axis in "xyz":
                lo, hi = spec.limits.get(axis, (0.0, 0.0))
                setattr(c, f"use_min_{axis}", True)
                setattr(c, f"use_max_{axis}", True)
                setattr(c, f"min_{axis}", lo)
                setattr(c, f"max_{axis}", hi)
            pb.lock_location = tuple(a not in spec.limits for a in "xyz")
            pb.lock_rotation = (True, True, True)
            pb.lock_scale = (True, True, True)
    for p in scene_desc.rig.properties:
        ob[p.name] = float(p.default)
        ui = ob.id_properties_ui(p.name)
        ui.update(min=p.min, max=p.max, soft_min=p.min, soft_max=p.max, default=p.default)
    for b in scene_desc.rig.bones:  # rest values (the head quaternion's w is 1 by default)
        for ch, spec in b.channels.items():
            t = scene_desc.targets[f"{b.name}.{ch}"]
            prop = ob.path_resolve(t.data_path)
            prop[t.index] = float(spec.get("default", 0.0)) * t.scale
    return ob


def _drivers(scene_desc, mesh_ob, arm_ob) -> None:
    key = mesh_ob.data.shape_keys
    for d in scene_desc.drivers:
        fc = key.key_blocks[d.shape].driver_add("value")
        drv = fc.driver
        drv.type = "SCRIPTED"
        names = {}
        for i, (channel, _k, _lo, _hi) in enumerate(d.terms):
            if channel in names:
                continue
            t = scene_desc.targets[channel]
            var = drv.variables.new()
            var.name = f"v{i}"
            # the driver reads the scene's value (scale × the rig's: radians for a rotation
            # keyed in degrees); the rig's k apply to the rig's value
            names[channel] = var.name if t.scale == 1 else f"{1 / t.scale!r}*{var.name}"
            if t.kind == "bone" and t.transform:
                var.type = "TRANSFORMS"
                tgt = var.targets[0]
                tgt.id = arm_ob
                tgt.bone_target = t.bone
                tgt.transform_type = t.transform
                tgt.transform_space = "LOCAL_SPACE"
            else:
                var.type = "SINGLE_PROP"
                tgt = var.targets[0]
                tgt.id_type = "OBJECT"
                tgt.id = arm_ob
                tgt.data_path = f"{t.data_path}[{t.index}]" if t.kind == "bone" else t.data_path
        drv.expression = d.expression(names)
        for m in list(fc.modifiers):  # driver F-curves come with a Generator modifier
            fc.modifiers.remove(m)


def build_character(scene_desc, name: str = "facecast", collection=None):
    """Create the body (with shape keys and drivers), the eyes and the face-board armature.

    Returns ``(body object, armature object)``.
    """
    collection = collection or bpy.context.scene.collection
    me = _mesh(f"{name}_body", scene_desc.vertices, scene_desc.loops, scene_desc.loop_start,
               scene_desc.loop_total)  # fmt: skip
    body = bpy.data.objects.new(f"{name}_body", me)
    body[TAG] = "body"
    collection.objects.link(body)
    if getattr(scene_desc, "colours", None) is not None:
        paint(body, scene_desc.colours, f"{name}_skin",
              getattr(scene_desc, "materials", {}).get("skin"),
              getattr(scene_desc, "lit_colours", None))  # fmt: skip
    body.shape_key_add(name="Basis", from_mix=False)
    for s, shape in enumerate(scene_desc.shapes):
        kb = body.shape_key_add(name=shape, from_mix=False)
        co = scene_desc.vertices + scene_desc.shape_offsets[s]
        kb.data.foreach_set("co", np.asarray(co, np.float32).ravel())
        kb.slider_min, kb.slider_max = 0.0, 1.0
        kb.value = 0.0  # Blender 5.0 creates shape keys at 1.0
    arm = _armature(scene_desc, f"{name}_rig", collection)
    neck = next((b.name for b in scene_desc.bones if b.deform), None)
    if neck:
        n = len(scene_desc.vertices)
        w = np.asarray(scene_desc.head_weights, np.float64)
        g_neck = body.vertex_groups.new(name=neck)
        g_root = body.vertex_groups.new(name="Root")
        g_root.add(list(range(n)), 1.0, "REPLACE")
        moved = np.flatnonzero(w > 0)
        # in bulk: one call per distinct weight (358 for ~4,700 head vertices), exact
        values, which = np.unique(w[moved], return_inverse=True)
        for k, value in enumerate(values):
            idx = moved[which == k].tolist()
            g_neck.add(idx, float(value), "REPLACE")
            g_root.add(idx, float(1.0 - value), "REPLACE")
        mod = body.modifiers.new("Armature", "ARMATURE")
        mod.object = arm
        if getattr(scene_desc, "mouth_light", None) is not None:
            body[MOUTH_LIGHT_KEY] = [float(c) for c in scene_desc.mouth_light]
            body[HEAD_BONE_KEY] = neck
    body.parent = arm
    for side, (v, loops, start, total) in scene_desc.eyes.items():
        eme = _mesh(f"{name}_eye_{side}", v, loops, start, total)
        eye = bpy.data.objects.new(f"{name}_eye_{side}", eme)
        eye[TAG] = f"eye_{side}"
        if side in getattr(scene_desc, "eye_colours", {}):
            paint(eye, scene_desc.eye_colours[side], f"{name}_eye_{side}",
                  getattr(scene_desc, "materials", {}).get("eye"))  # fmt: skip
        collection.objects.link(eye)
        bone = f"Eye_{side}"
        if bone in arm.data.bones:
            eye.parent = arm
            eye.parent_type = "BONE"
            eye.parent_bone = bone
            # keep the eye where it is: undo the bone's rest matrix (parenting is to the tail)
            eye.matrix_parent_inverse = (
                arm.matrix_world @ arm.data.bones[bone].matrix_local
                @ _translation(0.0, arm.data.bones[bone].length, 0.0)
            ).inverted()  # fmt: skip
    _drivers(scene_desc, body, arm)
    bpy.context.view_layer.update()
    return body, arm


def add_gaze_target(arm, distance: float | None = None):
    """The gaze-target mode: a ``Gaze`` bone ``distance`` in front of the point between the
    eye bones (a child of the neck, so it turns with the head) and a Damped Track on each eye
    bone aiming its −Y (the view direction) at it. Returns the bone's name; a second call
    returns the existing one. Without eye bones, raises FacecastError."""
    from facecast.character.scene import GAZE_BONE, GAZE_DISTANCE

    if GAZE_BONE in arm.data.bones:
        return GAZE_BONE
    eyes = [b for b in ("Eye_L", "Eye_R") if b in arm.data.bones]
    if len(eyes) != 2:
        raise FacecastError(f"{arm.name}: the face board has no Eye_L and Eye_R bones to aim")
    d = GAZE_DISTANCE if distance is None else float(distance)
    view = bpy.context.view_layer
    view.objects.active = arm
    arm.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    edit = arm.data.edit_bones
    mid = (edit[eyes[0]].head + edit[eyes[1]].head) / 2
    gb = edit.new(GAZE_BONE)
    gb.head = (mid.x, mid.y - d, mid.z)
    gb.tail = (mid.x, mid.y - d + 0.04, mid.z)  # resting with the identity orientation
    gb.use_deform = False
    if "Neck" in edit:
        gb.parent = edit["Neck"]
    bpy.ops.object.mode_set(mode="OBJECT")
    arm.pose.bones[GAZE_BONE].lock_rotation = (True, True, True)
    for eye in eyes:
        c = arm.pose.bones[eye].constraints.new("DAMPED_TRACK")
        c.name = "facecast gaze"
        c.target, c.subtarget = arm, GAZE_BONE
        c.track_axis = "TRACK_NEGATIVE_Y"
    return GAZE_BONE


def _translation(x: float, y: float, z: float):
    from mathutils import Matrix

    return Matrix.Translation((x, y, z))


def attach_board(board_desc, mesh_ob, collection=None, shape_offsets=None):
    """Put a face board on an existing mesh (an MPFB2 human, or any mesh with ARKit-named shape
    keys). With ``shape_offsets`` ({shape: (V, 3) offsets}, same topology as the CC0 base mesh)
    missing shape keys are added first. Returns the armature object."""
    collection = collection or bpy.context.scene.collection
    if mesh_ob.data.shape_keys is None:
        mesh_ob.shape_key_add(name="Basis", from_mix=False)
    keys = mesh_ob.data.shape_keys.key_blocks
    n = len(mesh_ob.data.vertices)
    base = np.empty(n * 3, np.float32)
    keys[0].data.foreach_get("co", base)
    for shape, off in (shape_offsets or {}).items():
        if shape in keys:
            continue
        kb = mesh_ob.shape_key_add(name=shape, from_mix=False)
        kb.data.foreach_set("co", base + np.asarray(off, np.float32).ravel())
        kb.value = 0.0
    present = [d for d in board_desc.drivers if d.shape in keys]
    if not present:
        raise FacecastError(
            f"{mesh_ob.name} has none of the shape keys rig {board_desc.rig.id} drives"
        )
    arm = _armature(board_desc, f"{mesh_ob.name}_board", collection)
    _drivers(dataclasses.replace(board_desc, drivers=tuple(present)), mesh_ob, arm)
    bpy.context.view_layer.update()
    return arm
