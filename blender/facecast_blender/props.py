"""Scene settings and state of the extension (PropertyGroups; no state in classes or modules)."""

from __future__ import annotations

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from facecast.anim.edit import REGIONS as _REGIONS
from facecast.app import ENGINES as _ENGINES
from facecast.app import GAZE_MODES as _GAZE
from facecast.retarget.mapping import DEFAULT_MAPPING
from facecast.rig import load_rig, rig_ids
from facecast.sources.registry import SOURCES as _SOURCES

# every menu from the core's registries: nothing typed twice
SOURCES = [(s.name, s.label or s.name, s.description) for s in _SOURCES.values()]
RIGS = [(r, r, load_rig(r).description.split(":")[0][:200]) for r in rig_ids()]
REGIONS = [("ALL", "Whole face", "")] + [(r, r.title(), "") for r in _REGIONS]
ENGINES = [(e, {"eevee": "EEVEE"}.get(e, e.title()), d) for e, d in _ENGINES.items()]
GAZE_MODES = [(g, {"rotation": "Eye rotation", "target": "Gaze target"}.get(g, g), d)
              for g, d in _GAZE.items()]  # fmt: skip


class FacecastClip(bpy.types.PropertyGroup):
    clip_id: IntProperty()
    category: StringProperty()
    emotion: StringProperty()
    duration: FloatProperty()


class FacecastSettings(bpy.types.PropertyGroup):
    # character and rig
    rig: EnumProperty(
        name="Rig",
        items=RIGS,
        default="mhx-panel",
        description="The facial control rig the board is built for",
    )
    board: PointerProperty(
        name="Face board",
        type=bpy.types.Object,
        description="The armature whose sliders the take drives",
    )
    body: PointerProperty(name="Body", type=bpy.types.Object)
    mapping: StringProperty(
        name="Mapping",
        default=DEFAULT_MAPPING,  # the core's default, as on the command line
        description="Preset id (paper, paper-fit, auto, auto-faceshift) or file",
    )
    gaze: EnumProperty(
        name="Gaze",
        items=GAZE_MODES,
        default="rotation",
        description="How the eyes follow a take",
    )
    # live
    source: EnumProperty(
        name="Source", items=SOURCES, default="livelinkface", description="The tracker to receive"
    )
    host: StringProperty(name="Host", default="127.0.0.1", description="Interface to listen on")
    port: IntProperty(
        name="Port",
        default=11111,
        min=0,
        max=65535,
        description="UDP or TCP port the tracker sends to",
    )
    allow: StringProperty(
        name="Allow",
        default="",
        description="Senders to accept: comma-separated addresses, CIDR ranges or host names "
        "(empty: any sender that reaches the interface)",
    )
    follow: StringProperty(
        name="Follow",
        default="",
        description="With several senders: the subject name, face id or sender address to keep "
        "(empty: the first seen)",
    )
    preview: BoolProperty(name="Preview", default=True, description="Pose the board live")
    status: StringProperty(name="Status", default="stopped")
    rate: FloatProperty(name="Rate", default=0.0)
    tracked: BoolProperty(name="Tracked", default=False)
    errors: IntProperty(name="Errors", default=0)
    latency_ms: FloatProperty(name="Latency (ms)", default=0.0)
    recorded: IntProperty(name="Recorded frames", default=0)
    calibrated: BoolProperty(name="Neutral calibrated", default=False)
    # recording
    use_range: BoolProperty(
        name="Punch in",
        default=False,
        description="Replace only the frame range of the loaded take",
    )
    punch_start: IntProperty(name="From", default=1, description="First frame replaced")
    punch_end: IntProperty(name="To", default=100, description="Last frame replaced")
    region: EnumProperty(
        name="Region",
        items=REGIONS,
        default="ALL",
        description="The part of the face the punch-in replaces",
    )
    blend: IntProperty(
        name="Blend", default=5, min=0, description="Frames of crossfade at each end"
    )
    # the take on the board
    take_path: StringProperty(
        name="Take", subtype="FILE_PATH", description="The take file (.fctake) on the board"
    )
    max_error: FloatProperty(
        name="Max error",
        default=0.002,
        min=1e-6,
        precision=4,
        description="Simplify: the largest deviation allowed, rig units",
    )
    align: BoolProperty(
        name="Align axes",
        default=True,
        description="Simplify: keys of a control's axes at the same frames",
    )
    # Gesticon
    db_path: StringProperty(
        name="Library",
        subtype="FILE_PATH",
        description="The Gesticon clip library (empty: the default one)",
    )
    search_text: StringProperty(
        name="Search", description="Words in a clip's name, tags or emotion"
    )
    clips: CollectionProperty(type=FacecastClip)
    clip_index: IntProperty()
    clip_name: StringProperty(name="Name", description="The clip's name in the library")
    clip_category: StringProperty(
        name="Category",
        default="emotion",
        description="emotion, gesture, gloss, viseme, expression or other",
    )
    clip_emotion: StringProperty(name="Emotion", description="The emotion the clip shows, if any")
    clip_tags: StringProperty(name="Tags", description="Comma-separated")
    clip_performer: StringProperty(name="Performer", description="Who performed it")
    # calibration
    source_shape: StringProperty(
        name="Source shape", description="Tracker channel whose mapping row the pose stores"
    )
    # render
    engine: EnumProperty(
        name="Engine", items=ENGINES, default="workbench", description="Render engine"
    )
    render_path: StringProperty(
        name="Video", subtype="FILE_PATH", default="//facecast.mp4", description="The MP4 to write"
    )
    side_video: StringProperty(
        name="Performer video",
        subtype="FILE_PATH",
        description="The performer's video, shown on the left of the render (needs imageio-ffmpeg)",
    )
    # the judge (re-tracking the rendered video)
    judge_python: StringProperty(
        name="Judge Python",
        subtype="FILE_PATH",
        description="A Python with facecast and MediaPipe (pip install 'facecast[mediapipe]', "
        "e.g. a facecast checkout's .venv/bin/python) that re-tracks the video; empty: "
        "Blender's own Python, if MediaPipe is installed there",
    )
    judge_calibration: StringProperty(
        name="Judge calibration",
        subtype="FILE_PATH",
        description="An eval calibrate result of this character (calibration.json): the judge "
        "also gives mean r without the channels it found the tracker cannot see (optional)",
    )
    job_status: StringProperty(
        name="Job status",
        description="What Render Video or Judge Video, run from the panel, is doing or last did",
    )
    judge_report: StringProperty(
        name="Judge report",
        description="The last judgement of the video, as JSON (the panel shows its summary)",
    )


CLASSES = (FacecastClip, FacecastSettings)


def register() -> None:
    bpy.types.Scene.facecast = PointerProperty(type=FacecastSettings)


def unregister() -> None:
    del bpy.types.Scene.facecast
