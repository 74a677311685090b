"""The facecast panels in the 3D viewport's sidebar (N panel, tab "facecast")."""

from __future__ import annotations

import bpy

from . import runtime


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "facecast"


class FACECAST_PT_character(_Panel, bpy.types.Panel):
    bl_label = "Character"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        col.prop(s, "rig")
        row = col.row(align=True)
        row.operator("facecast.build_character", icon="USER")
        row.operator("facecast.attach_board", icon="LINKED")
        col.prop(s, "board")
        col.prop(s, "mapping")
        col.prop(s, "gaze")


class FACECAST_PT_live(_Panel, bpy.types.Panel):
    bl_label = "Live"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        col.prop(s, "source")
        row = col.row(align=True)
        row.prop(s, "host")
        row.prop(s, "port")
        col.prop(s, "allow")
        col.prop(s, "follow")
        row = col.row(align=True)
        row.operator("facecast.live_start", icon="PLAY")
        row.operator("facecast.live_stop", icon="PAUSE")
        col.prop(s, "preview")
        box = col.box()
        box.label(text=f"Status: {s.status}")
        box.label(text=f"Rate: {s.rate:.1f} fps   Tracked: {'yes' if s.tracked else 'no'}")
        box.label(text=f"Errors: {s.errors}   Latency: {s.latency_ms:.1f} ms")
        row = col.row(align=True)
        row.operator("facecast.calibrate_neutral", icon="MOD_SMOOTH")
        row.label(text="calibrated" if s.calibrated else "")


def recording_text(settings, session, fps: float) -> str | None:
    """What the Record panel shows while recording: the frames so far and their length at the
    tracker's rate (redrawn by the live timer, so it advances as frames arrive)."""
    if session is None or not session.recording:
        return None
    rate = settings.rate or fps
    return f"{settings.recorded} frames, {settings.recorded / max(rate, 1e-6):.1f} s"


class FACECAST_PT_record(_Panel, bpy.types.Panel):
    bl_label = "Record"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        row = col.row(align=True)
        row.operator("facecast.record_start", icon="REC")
        row.operator("facecast.record_stop", icon="SNAP_FACE")
        text = recording_text(s, runtime.session(), context.scene.render.fps)
        if text:
            col.label(text=text, icon="REC")
        col.prop(s, "use_range")
        sub = col.column()
        sub.active = s.use_range
        row = sub.row(align=True)
        row.prop(s, "punch_start")
        row.prop(s, "punch_end")
        sub.prop(s, "region")
        sub.prop(s, "blend")


class FACECAST_PT_edit(_Panel, bpy.types.Panel):
    bl_label = "Take"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        col.prop(s, "take_path")
        col.operator("facecast.load_take", icon="FILE_FOLDER")
        row = col.row(align=True)
        row.prop(s, "max_error")
        row.prop(s, "align")
        col.operator("facecast.simplify", icon="IPO_BEZIER")  # with the scene's Max error
        col.operator("facecast.resolve", icon="FILE_REFRESH")
        col.separator()
        col.label(text="Calibration")
        col.prop(s, "source_shape")
        row = col.row(align=True)
        row.operator("facecast.store_row", icon="POSE_HLT")
        row.operator("facecast.solve_mapping", icon="AUTO")


class FACECAST_UL_clips(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index=0):
        layout.label(
            text=f"{item.name}  ({item.category}{', ' + item.emotion if item.emotion else ''})"
        )
        layout.label(text=f"{item.duration:.1f} s")


class FACECAST_PT_gesticon(_Panel, bpy.types.Panel):
    bl_label = "Gesticon"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        col.prop(s, "db_path")
        row = col.row(align=True)
        row.prop(s, "search_text", text="")
        row.operator("facecast.gesticon_search", icon="VIEWZOOM", text="")
        col.template_list("FACECAST_UL_clips", "", s, "clips", s, "clip_index", rows=4)
        col.operator("facecast.gesticon_insert", icon="IMPORT")
        box = col.box()
        box.prop(s, "clip_name")
        box.prop(s, "clip_category")
        box.prop(s, "clip_emotion")
        box.prop(s, "clip_tags")
        box.prop(s, "clip_performer")
        box.operator("facecast.gesticon_save", icon="EXPORT")


class FACECAST_PT_render(_Panel, bpy.types.Panel):
    bl_label = "Render"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        col.prop(s, "engine")
        col.prop(s, "render_path")
        col.prop(s, "side_video")
        col.operator("facecast.render", icon="RENDER_ANIMATION")


CLASSES = (
    FACECAST_PT_character,
    FACECAST_PT_live,
    FACECAST_PT_record,
    FACECAST_PT_edit,
    FACECAST_UL_clips,
    FACECAST_PT_gesticon,
    FACECAST_PT_render,
)
