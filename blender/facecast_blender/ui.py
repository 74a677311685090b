"""The facecast panels in the 3D viewport's sidebar (N panel, tab "facecast")."""

from __future__ import annotations

import json

import bpy

from . import runtime


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "facecast"


#: a field's label takes this share of the sidebar's width; labels are at most one word so they
#: fit the default width (tests/blender/test_panels.py measures them with Blender's UI font);
#: the property's full description is its tooltip
LABEL_SHARE = 0.36


def field(layout, data, prop: str, label: str) -> None:
    """``label`` on the left, the property's field (no label of its own) on the right."""
    split = layout.split(factor=LABEL_SHARE, align=True)
    split.label(text=label)
    split.prop(data, prop, text="")


class FACECAST_PT_character(_Panel, bpy.types.Panel):
    bl_label = "Character"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        field(col, s, "rig", "Rig")
        row = col.row(align=True)
        row.operator("facecast.build_character", icon="USER", text="Build")
        row.operator("facecast.attach_board", icon="LINKED", text="Attach")
        field(col, s, "board", "Board")
        field(col, s, "mapping", "Mapping")
        field(col, s, "gaze", "Gaze")


class FACECAST_PT_live(_Panel, bpy.types.Panel):
    bl_label = "Live"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        field(col, s, "source", "Source")
        field(col, s, "host", "Host")
        field(col, s, "port", "Port")
        field(col, s, "allow", "Allow")
        field(col, s, "follow", "Follow")
        row = col.row(align=True)
        row.operator("facecast.live_start", icon="PLAY", text="Start")
        row.operator("facecast.live_stop", icon="PAUSE", text="Stop")
        col.prop(s, "preview")
        box = col.box()
        box.label(text=f"Status: {s.status}")
        box.label(text=f"Rate: {s.rate:.1f} fps   Tracked: {'yes' if s.tracked else 'no'}")
        box.label(text=f"Errors: {s.errors}   Latency: {s.latency_ms:.1f} ms")
        box.label(text=f"Neutral: {'set' if s.calibrated else 'not set'}")
        col.operator("facecast.calibrate_neutral", icon="MOD_SMOOTH", text="Capture Neutral")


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
        row.operator("facecast.record_start", icon="REC", text="Record")
        row.operator("facecast.record_stop", icon="SNAP_FACE", text="Stop")
        text = recording_text(s, runtime.session(), context.scene.render.fps)
        if text:
            col.label(text=text, icon="REC")
        col.prop(s, "use_range")
        sub = col.column()
        sub.active = s.use_range
        row = sub.row(align=True)
        row.prop(s, "punch_start")
        row.prop(s, "punch_end")
        field(sub, s, "region", "Region")
        sub.prop(s, "blend")


class FACECAST_PT_edit(_Panel, bpy.types.Panel):
    bl_label = "Take"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        field(col, s, "take_path", "Take")
        col.operator("facecast.load_take", icon="FILE_FOLDER", text="Load Take")
        field(col, s, "max_error", "Max error")
        col.prop(s, "align")
        col.operator("facecast.simplify", icon="IPO_BEZIER", text="Simplify")  # the scene's error
        col.operator("facecast.resolve", icon="FILE_REFRESH", text="Re-solve")
        col.separator()
        col.label(text="Calibration")
        field(col, s, "source_shape", "Channel")
        row = col.row(align=True)
        row.operator("facecast.store_row", icon="POSE_HLT", text="Store Row")
        row.operator("facecast.solve_mapping", icon="AUTO", text="Solve")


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
        field(col, s, "db_path", "Library")
        row = col.row(align=True)
        row.prop(s, "search_text", text="")
        row.operator("facecast.gesticon_search", icon="VIEWZOOM", text="")
        col.template_list("FACECAST_UL_clips", "", s, "clips", s, "clip_index", rows=4)
        col.operator("facecast.gesticon_insert", icon="IMPORT", text="Insert at Frame")
        box = col.box()
        field(box, s, "clip_name", "Name")
        field(box, s, "clip_category", "Category")
        field(box, s, "clip_emotion", "Emotion")
        field(box, s, "clip_tags", "Tags")
        field(box, s, "clip_performer", "Performer")
        box.operator("facecast.gesticon_save", icon="EXPORT", text="Save as Clip")


class FACECAST_PT_render(_Panel, bpy.types.Panel):
    bl_label = "Render"

    def draw(self, context):
        s = context.scene.facecast
        col = self.layout.column()
        field(col, s, "engine", "Engine")
        field(col, s, "render_path", "Video")
        field(col, s, "side_video", "Beside")
        col.operator("facecast.render", icon="RENDER_ANIMATION", text="Render Video")
        field(col, s, "judge_python", "Judge")
        field(col, s, "judge_calibration", "Visibility")
        col.operator("facecast.judge", icon="VIEWZOOM", text="Judge Video")
        if s.job_status:
            from .ops import running_job

            col.label(text=s.job_status, icon="TIME" if running_job() else "INFO")
        if s.judge_report:
            from .ops import judge_lines

            box = col.box()
            for line in judge_lines(json.loads(s.judge_report)):
                box.label(text=line)


CLASSES = (
    FACECAST_PT_character,
    FACECAST_PT_live,
    FACECAST_PT_record,
    FACECAST_PT_edit,
    FACECAST_UL_clips,
    FACECAST_PT_gesticon,
    FACECAST_PT_render,
)
