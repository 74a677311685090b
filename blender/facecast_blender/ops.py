"""Operators: each is a thin call into the facecast core, then a refresh of what Blender shows.

Takes live as ``.fctake`` files (the core's format) under the extension's user folder unless the
user picks another path; the take on the board is reloaded from its file after every core edit,
and hand-made keys stay in the board's edit action (blend *Combine*) on top of the capture.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import bpy
from bpy.props import FloatProperty, IntProperty, StringProperty

from . import animate, character, runtime


def user_dir() -> Path:
    """The extension's user folder (kept across upgrades), or Blender's user data folder when
    loaded as a plain module (tests, scripts)."""
    try:
        return Path(bpy.utils.extension_path_user(__package__, create=True))
    except (ValueError, RuntimeError, TypeError):
        return Path(bpy.utils.user_resource("DATAFILES", path="facecast", create=True))


def assets_path() -> str | None:
    """The character data: ``$FACECAST_ASSETS`` when set, else the packed CC0 face data the
    extension zip bundles (``data/face.npz``), else the core's default (the ``anny`` wheel)."""
    if os.environ.get("FACECAST_ASSETS"):
        return None
    packed = Path(__file__).with_name("data") / "face.npz"
    return str(packed) if packed.is_file() else None


def _settings(context):
    return context.scene.facecast


class _CoreOperator:
    """Mixin: ``execute`` runs the operator's ``run`` (a call into the core); an error of the
    user's input or environment (a FacecastError, or the file system's OSError) becomes the
    operator's error report and cancels it, with nothing changed. Anything else is a bug: it is
    not caught, so Blender shows its traceback in the console."""

    def execute(self, context):
        try:
            result = self.run(context)
        except _core_errors() as e:
            return _report_error(self, e)
        return result or {"FINISHED"}


def _rig_id(s) -> str:
    """The rig of the scene's face board (or the chosen rig before there is a board)."""
    return s.board.get(character.RIG_KEY, s.rig) if s.board else s.rig


def _report_error(op, e: Exception) -> set[str]:
    op.report({"ERROR"}, str(e))
    return {"CANCELLED"}


def _core_errors():
    from facecast.errors import FacecastError

    return (FacecastError, OSError)


def load_take_on_board(context, path: str | os.PathLike) -> None:
    """Put the take file on the scene's board and remember it as the take being edited."""
    from facecast.takes import load_take

    s = _settings(context)
    animate.put_take(context.scene, s.board, load_take(path), Path(path).stem, s.gaze)
    s.take_path = str(path)


class FACECAST_OT_build_character(_CoreOperator, bpy.types.Operator):
    """Build the MakeHuman face character (CC0) with its face board and drivers"""

    bl_idname = "facecast.build_character"
    bl_label = "Build Character"
    bl_options = {"REGISTER", "UNDO"}

    def run(self, context):
        from facecast.character import FaceModel
        from facecast.character.scene import character_scene
        from facecast.rig.model import load_rig

        s = _settings(context)
        desc = character_scene(FaceModel.load(assets_path()), load_rig(s.rig))
        body, arm = character.build_character(desc)
        s.body, s.board = body, arm
        from . import render

        render.frame_face(context.scene, body)  # the portrait camera and lights of `render`
        r = context.scene.render  # and its size, which Output Properties can change
        (r.resolution_x, r.resolution_y), r.resolution_percentage = render.PORTRAIT_SIZE, 100
        _fit_camera_frames(context)
        self.report({"INFO"}, f"{len(desc.shapes)} shape keys, {len(desc.bones)} bones")


def _fit_camera_frames(context) -> None:
    """Fit the portrait camera's frame to each 3D view of the open window (frame_face has turned
    them to look through it); nothing when Blender runs without a window."""
    screen = context.window.screen if context.window else None
    for area in screen.areas if screen else ():
        region = next((r for r in area.regions if r.type == "WINDOW"), None)
        if area.type == "VIEW_3D" and region is not None:
            with context.temp_override(area=area, region=region):
                bpy.ops.view3d.view_center_camera()


class FACECAST_OT_attach_board(_CoreOperator, bpy.types.Operator):
    """Attach a face board to the active mesh: an MPFB2 human (same topology as the CC0 base
    mesh; the face shapes are added) or any mesh with ARKit-named shape keys (ARKit board)"""

    bl_idname = "facecast.attach_board"
    bl_label = "Attach Face Board"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def run(self, context):
        import numpy as np
        from mathutils import Vector

        from facecast.character import load_assets
        from facecast.character.scene import board_scene
        from facecast.rig.model import load_rig

        s = _settings(context)
        ob = context.active_object
        rig = load_rig(s.rig)
        offsets = None
        n = len(ob.data.vertices)
        a = load_assets(assets_path())
        if n in (len(a.vertices), len(a.body)):  # MakeHuman topology: add the CC0 shapes
            index = slice(None) if n == len(a.vertices) else a.body
            offsets = {}
            for d in rig.drivers:
                idx, dv = a.shape(d.shape)
                full = np.zeros((len(a.vertices), 3), np.float32)
                full[idx] = dv
                offsets[d.shape] = full[index]
        lo = np.array(ob.bound_box).min(0)
        hi = np.array(ob.bound_box).max(0)
        top = ob.matrix_world @ Vector(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2]))
        pivot = (top.x, top.y, top.z - 0.15)
        eyes = [
            (top.x + 0.03, top.y - 0.08, top.z - 0.1),
            (top.x - 0.03, top.y - 0.08, top.z - 0.1),
        ]
        arm = character.attach_board(board_scene(rig, pivot, eyes), ob, shape_offsets=offsets)
        s.body, s.board = ob, arm


class FACECAST_OT_load_take(_CoreOperator, bpy.types.Operator):
    """Put a baked take (.fctake) on the face board: capture layer plus an edit layer"""

    bl_idname = "facecast.load_take"
    bl_label = "Load Take"
    bl_options = {"REGISTER", "UNDO"}
    filepath: StringProperty(subtype="FILE_PATH")

    @classmethod
    def poll(cls, context):
        return _settings(context).board is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def run(self, context):
        load_take_on_board(context, bpy.path.abspath(self.filepath))


class FACECAST_OT_live_start(_CoreOperator, bpy.types.Operator):
    """Start receiving the tracker in the background and preview it on the face board"""

    bl_idname = "facecast.live_start"
    bl_label = "Start"

    @classmethod
    def poll(cls, context):
        return runtime.session() is None

    def run(self, context):
        from facecast.live import LiveSession

        s = _settings(context)
        rig = _rig_id(s)
        allow = s.allow.split(",") if s.allow.strip() else None
        session = LiveSession(
            s.source, s.port, s.host, s.mapping, rig, allow=allow, follow=s.follow or None
        ).start()
        runtime.start(context.scene, session)
        s.status = f"live on {s.host}:{session.receiver.port}"


class FACECAST_OT_live_stop(bpy.types.Operator):
    """Stop receiving (a recording in progress is saved first)"""

    bl_idname = "facecast.live_stop"
    bl_label = "Stop"

    @classmethod
    def poll(cls, context):
        return runtime.session() is not None

    def execute(self, context):
        runtime.stop()
        _settings(context).status = "stopped"
        return {"FINISHED"}


class FACECAST_OT_calibrate_neutral(_CoreOperator, bpy.types.Operator):
    """Take the performer's current face as neutral (subtracted from every later frame)"""

    bl_idname = "facecast.calibrate_neutral"
    bl_label = "Capture Neutral"

    @classmethod
    def poll(cls, context):
        return runtime.session() is not None

    def run(self, context):
        runtime.session().capture_neutral()
        _settings(context).calibrated = True


class FACECAST_OT_record_start(_CoreOperator, bpy.types.Operator):
    """Record every received frame (journaled to disk) until Stop Recording"""

    bl_idname = "facecast.record_start"
    bl_label = "Record"

    @classmethod
    def poll(cls, context):
        s = runtime.session()
        return s is not None and not s.recording

    def run(self, context):
        path = user_dir() / "takes" / time.strftime("take-%Y%m%d-%H%M%S.fctake")
        path.parent.mkdir(parents=True, exist_ok=True)
        runtime.session().start_recording(path, {"blender_scene": context.scene.name})
        context.scene["facecast_recording"] = str(path)


class FACECAST_OT_record_stop(_CoreOperator, bpy.types.Operator):
    """Finish the take, bake it onto the rig (in bulk) and put it on the board; with Punch In,
    only the chosen range and region of the loaded take is replaced, with blended ends"""

    bl_idname = "facecast.record_stop"
    bl_label = "Stop Recording"

    @classmethod
    def poll(cls, context):
        s = runtime.session()
        return s is not None and s.recording

    def run(self, context):
        from facecast.app import Punch, finish_recording

        s = _settings(context)
        punch = None
        if s.use_range and s.take_path:
            region = None if s.region == "ALL" else s.region
            punch = Punch(bpy.path.abspath(s.take_path), s.punch_start, s.punch_end, region,
                          s.blend)  # fmt: skip
        path = finish_recording(
            runtime.session(), context.scene.get("facecast_recording", ""),
            context.scene.render.fps, s.mapping, _rig_id(s), punch,
        )  # fmt: skip
        if s.board is not None:
            load_take_on_board(context, path)
        self.report({"INFO"}, f"take saved: {path}")


class FACECAST_OT_simplify(_CoreOperator, bpy.types.Operator):
    """Reduce the keys of the take on the board within a maximum error (rig units)"""

    bl_idname = "facecast.simplify"
    bl_label = "Simplify"
    bl_options = {"REGISTER", "UNDO"}
    max_error: FloatProperty(
        name="Max error", default=0.002, min=1e-6, precision=4,
        description="Largest deviation, rig units (default: the scene's Max error setting)",
    )  # fmt: skip

    @classmethod
    def poll(cls, context):
        return bool(_settings(context).take_path) and _settings(context).board is not None

    def run(self, context):
        from facecast.pipeline import simplify_take

        s = _settings(context)
        # the scene's setting unless the caller gave one (the panel and Python alike)
        given = self.properties.is_property_set("max_error")
        max_error = self.max_error if given else s.max_error
        r = simplify_take(bpy.path.abspath(s.take_path), max_error, align=s.align)
        load_take_on_board(context, r.path)
        self.report(
            {"INFO"},
            f"keys {r.keys_before} -> {r.keys_after}, measured max error {r.max_error:.5f}",
        )


class FACECAST_OT_resolve(_CoreOperator, bpy.types.Operator):
    """Bake the take's raw frames again with another mapping"""

    bl_idname = "facecast.resolve"
    bl_label = "Re-solve with Mapping"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return bool(_settings(context).take_path) and _settings(context).board is not None

    def run(self, context):
        from facecast.app import resolve_take

        s = _settings(context)
        path = resolve_take(bpy.path.abspath(s.take_path), s.mapping, context.scene.render.fps,
                            _rig_id(s))  # fmt: skip
        load_take_on_board(context, path)


def _mapping_file(s) -> Path:
    """The editable mapping of this scene: a copy of the chosen preset in the user folder."""
    from facecast.retarget.mapping import load_mapping

    if s.mapping.endswith(".json"):
        return Path(bpy.path.abspath(s.mapping))
    path = user_dir() / "mappings" / f"{s.mapping}-edited.json"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        load_mapping(s.mapping).save(path)
    return path


class FACECAST_OT_store_row(_CoreOperator, bpy.types.Operator):
    """Store the board's current pose as the mapping row of the chosen tracker channel"""

    bl_idname = "facecast.store_row"
    bl_label = "Store Pose as Row"

    @classmethod
    def poll(cls, context):
        s = _settings(context)
        return s.board is not None and bool(s.source_shape)

    def run(self, context):
        from facecast.retarget.mapping import load_mapping
        from facecast.retarget.solve import set_row

        s = _settings(context)
        path = _mapping_file(s)
        rig = _rig_id(s)
        from facecast.rig.model import load_rig

        r = load_rig(rig)
        pose = {
            c: v
            for c, v in animate.read_pose(s.board).items()
            if r.index[c] < r.n_control_channels and abs(v) > 1e-9
        }
        set_row(load_mapping(path), s.source_shape, pose, r).save(path)
        s.mapping = str(path)
        self.report({"INFO"}, f"row {s.source_shape}: {len(pose)} controls -> {path.name}")


class FACECAST_OT_solve_mapping(_CoreOperator, bpy.types.Operator):
    """Solve the mapping automatically from the character's face shapes (bounded least squares)"""

    bl_idname = "facecast.solve_mapping"
    bl_label = "Solve Mapping"

    def run(self, context):
        from facecast.retarget.solve import solve_geometric

        s = _settings(context)
        rig = _rig_id(s)
        m = solve_geometric(rig=rig, source_schema="arkit52")
        path = user_dir() / "mappings" / f"solved-{rig}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        m.save(path)
        s.mapping = str(path)


def _gesticon(s, create: bool = False):
    """The scene's clip library; only saving a clip creates it (a search of a mistyped path is
    an error, not a new empty library)."""
    from facecast.gesticon.library import Gesticon

    return Gesticon(bpy.path.abspath(s.db_path) if s.db_path else None, create=create)


class FACECAST_OT_gesticon_search(_CoreOperator, bpy.types.Operator):
    """Search the Gesticon (name, notes, performer, tags)"""

    bl_idname = "facecast.gesticon_search"
    bl_label = "Search"

    def run(self, context):
        s = _settings(context)
        found = _gesticon(s).search(text=s.search_text or None)
        s.clips.clear()
        for c in found:
            item = s.clips.add()
            item.name, item.clip_id, item.category = c.name, c.id, c.category
            item.emotion, item.duration = c.emotion or "", c.duration


class FACECAST_OT_gesticon_insert(_CoreOperator, bpy.types.Operator):
    """Insert the selected clip into the take at the current frame (blended)"""

    bl_idname = "facecast.gesticon_insert"
    bl_label = "Insert at Frame"
    bl_options = {"REGISTER", "UNDO"}
    blend: IntProperty(name="Blend", default=5, min=0)

    @classmethod
    def poll(cls, context):
        s = _settings(context)
        return bool(s.take_path) and len(s.clips) > 0

    def run(self, context):
        from facecast.anim.insert import insert_curves
        from facecast.takes import load_take

        s = _settings(context)
        clip = _gesticon(s).take(s.clips[s.clip_index].clip_id)
        path = bpy.path.abspath(s.take_path)
        out = insert_curves(load_take(path), clip, context.scene.frame_current, self.blend)
        out.save(path)
        load_take_on_board(context, path)


class FACECAST_OT_gesticon_save(_CoreOperator, bpy.types.Operator):
    """Store the take on the board in the Gesticon with its classification"""

    bl_idname = "facecast.gesticon_save"
    bl_label = "Save Take to Gesticon"

    @classmethod
    def poll(cls, context):
        s = _settings(context)
        return bool(s.take_path) and bool(s.clip_name.strip())

    def run(self, context):
        from facecast.takes import load_take

        s = _settings(context)
        tags = [t.strip() for t in s.clip_tags.split(",") if t.strip()]
        clip_id = _gesticon(s, create=True).add(
            load_take(bpy.path.abspath(s.take_path)), s.clip_name, s.clip_category or "other",
            s.clip_emotion or None, tags, s.clip_performer or None,
        )  # fmt: skip
        self.report({"INFO"}, f"clip {clip_id} saved")


class _Beside:
    """Mixin for an operator whose work runs beside Blender's interface. ``invoke`` (a click in
    the panel) starts it with ``begin(context)``, a work object with ``running()``,
    ``status()`` (a short line for the Render panel), ``stop()``, ``end()`` (its report line,
    once it is no longer running; raises if it failed or was stopped, ``failed()`` then being
    the panel's short line) and ``close()``; a timer polls it and the panel shows its
    status. Esc stops it. Without a window (scripts, Blender in the background) the operator
    runs to the end in ``execute`` instead. One such work at a time."""

    _work = None
    _timer = None

    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        if _busy[0] is not None:
            self.report({"ERROR"}, f"{_busy[0]} is still running")
            return {"CANCELLED"}
        try:
            self._work = self.begin(context)
        except _core_errors() as e:
            return _report_error(self, e)
        _busy[0] = self.bl_label
        _settings(context).job_status = self._work.status()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._work.stop()
            return {"PASS_THROUGH"}  # Blender's render job stops at Esc too
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        s = _settings(context)
        running = self._work.running()
        s.job_status = self._work.status()
        runtime.redraw()
        if running:
            return {"PASS_THROUGH"}
        context.window_manager.event_timer_remove(self._timer)
        _busy[0] = None
        try:
            line = self._work.end()
        except _core_errors() as e:  # the whole line in the report, a short one in the panel
            s.job_status = self._work.failed()
            return _report_error(self, e)
        finally:
            self._work.close()
        s.job_status = self._work.status()
        self.report({"INFO"}, line)
        runtime.redraw()
        return {"FINISHED"}

    def cancel(self, context):  # Blender ends the operator (a file loaded, the window closed)
        context.window_manager.event_timer_remove(self._timer)
        _busy[0] = None
        self._work.stop()
        self._work.close()


#: The label of the operator whose work is running beside the interface, if one is.
_busy: list[str | None] = [None]


def running_job() -> str | None:
    """Render Video or Judge Video while it runs beside the interface, else None."""
    return _busy[0]


def _clock(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m}:{s:02d}"


class _RenderWork:
    """Render Video beside the interface: Blender's own render job (its window, the status
    bar's progress, Esc), the panel showing the frames done and the time left."""

    def __init__(self, job) -> None:
        self.job, self.out = job, None
        job.start(invoke=True)

    def running(self) -> bool:
        return self.job.running()

    def status(self) -> str:
        j = self.job
        if self.out is not None:
            return f"Rendered in {_clock(j.times[-1])}"
        left = j.seconds_left()
        return f"Frame {j.done}/{j.total}" + ("" if left is None else f", {_clock(left)} left")

    def stop(self) -> None:  # Blender's render job stops itself at Esc
        pass

    def failed(self) -> str:
        j = self.job
        return f"Stopped at {j.done}/{j.total}" if j.done < j.total else "Render failed"

    def end(self) -> str:
        self.out = self.job.finish()
        return f"rendered {self.out} ({self.job.total} frames in {_clock(self.job.times[-1])})"

    def close(self) -> None:
        self.job.close()


class FACECAST_OT_render(_Beside, _CoreOperator, bpy.types.Operator):
    """Render the take to a video at the scene's output size (optionally beside the performer's
    video). From the panel Blender stays live while it renders: the panel shows the frames done
    and the time left, and Esc stops it, leaving nothing half-written"""

    bl_idname = "facecast.render"
    bl_label = "Render Video"

    def _job(self, context):
        from . import render

        s = _settings(context)
        return render.VideoRender(
            context.scene, bpy.path.abspath(s.render_path), s.engine,
            render.output_size(context.scene),
            side_video=bpy.path.abspath(s.side_video) if s.side_video else None,
        )  # fmt: skip

    def begin(self, context):
        job = self._job(context)
        try:
            return _RenderWork(job)
        except BaseException:
            job.close()
            raise

    def run(self, context):
        self.report({"INFO"}, f"rendered {self._job(context).run()}")


class _JudgeWork:
    """Judge Video beside the interface: the judge runs in a thread (MediaPipe here, or the
    Judge Python as a process), the panel shows the frames judged and the time left (the
    seconds while it starts); Esc stops it."""

    def __init__(self, args: tuple, scene) -> None:
        import threading

        self.args, self.scene = args, scene
        self.stopper = threading.Event()
        self.result: dict | None = None
        self.error: BaseException | None = None
        self.t0 = time.monotonic()
        self.tracked: tuple[int, int | None, float] | None = None  # done, total, when
        self.first: tuple[int, int | None, float] | None = None  # the first frame's
        self.thread = threading.Thread(target=self._judge, daemon=True)
        self.thread.start()

    def _judge(self) -> None:
        try:
            self.result = FACECAST_OT_judge.judge(*self.args, stop=self.stopper,
                                                  progress=self._tracked)  # fmt: skip
        except BaseException as e:  # raised again in Blender's thread, by end()
            self.error = e

    def running(self) -> bool:
        return self.thread.is_alive()

    def _tracked(self, done: int, total: int | None) -> None:
        self.tracked = (done, total, time.monotonic())
        if self.first is None:
            self.first = self.tracked

    def status(self) -> str:
        took = time.monotonic() - self.t0
        if self.result is not None:
            return f"Judged in {took:.0f} s"
        if self.tracked is None or not self.tracked[1]:  # starting (MediaPipe's model loads)
            return f"Judging, {took:.0f} s"
        done, total, when = self.tracked
        if done == self.first[0]:
            return f"Judged {done}/{total}"
        pace = (when - self.first[2]) / (done - self.first[0])  # since the tracker started
        return f"Judged {done}/{total}, {_clock(pace * (total - done))} left"

    def stop(self) -> None:
        self.stopper.set()

    def failed(self) -> str:
        return "Judging stopped" if self.stopper.is_set() else "Judging failed"

    def end(self) -> str:
        if self.error is not None:
            raise self.error
        return FACECAST_OT_judge.keep(self.scene, self.result)

    def close(self) -> None:
        pass


class FACECAST_OT_judge(_Beside, _CoreOperator, bpy.types.Operator):
    """Re-track the rendered video with a face tracker (MediaPipe) and compare what it sees with
    the take: faces detected, how closely each channel follows, the emotions it recognises.
    From the panel Blender stays live while it judges; Esc stops it"""

    bl_idname = "facecast.judge"
    bl_label = "Judge Video"

    def judge_args(self, context) -> tuple:
        from facecast.errors import FacecastError

        s = _settings(context)
        if not s.take_path:
            raise FacecastError("no take on the board: load or record one, render it, then judge")
        python = bpy.path.abspath(s.judge_python) if s.judge_python else None
        cal = bpy.path.abspath(s.judge_calibration) if s.judge_calibration else None
        return bpy.path.abspath(s.render_path), bpy.path.abspath(s.take_path), python, cal

    @staticmethod
    def judge(video, take, python, calibration, stop=None, progress=None) -> dict:
        """``facecast.app.judge_render`` (no bpy: it runs in a thread from the panel)."""
        from facecast.app import judge_render
        from facecast.errors import FacecastError

        try:
            return judge_render(video, take, python=python, calibration=calibration, stop=stop,
                                progress=progress)  # fmt: skip
        except FacecastError as e:
            if python is None and str(e) != "judging stopped":  # say where else it can run
                raise FacecastError(f"{e} (or set Judge Python to a Python that has "
                                    f"facecast[mediapipe])") from None  # fmt: skip
            raise

    @staticmethod
    def keep(scene, d: dict) -> str:
        """The judgement into the scene's settings (the panel's summary); its report line."""
        import json

        keep = ("video", "reference", "frames", "detected", "mean_r", "mean_r_seen", "unseen",
                "flat", "gaze_r", "gaze_r_open", "channels", "emotions", "recognised",
                "labelled", "jaccard", "notes")  # fmt: skip
        scene.facecast.judge_report = json.dumps({k: d.get(k) for k in keep})
        return "; ".join(judge_lines(d))

    def begin(self, context):
        return _JudgeWork(self.judge_args(context), context.scene)

    def run(self, context):
        d = self.judge(*self.judge_args(context))
        self.report({"INFO"}, self.keep(context.scene, d))


def judge_lines(d: dict) -> list[str]:
    """The Render panel's summary of a judgement (short lines: the sidebar is narrow)."""
    lines = [f"Faces {d['detected']:.0%}"]
    if d.get("mean_r") is not None:
        lines.append(f"Mean r {d['mean_r']:.2f} ({len(d['channels'])} ch)")
    if d.get("mean_r_seen") is not None:  # with a calibration: without what the judge cannot see
        lines.append(f"Seen r {d['mean_r_seen']:.2f} ({len(d['channels']) - len(d['unseen'])} ch)")
    if d.get("gaze_r") is not None:
        lines.append(f"Gaze r {d['gaze_r']:.2f}")
    if d.get("labelled"):
        lines.append(f"Recognised {d['recognised']} of {d['labelled']}")
        lines += [f"{want} as {got or 'none'}" for want, got in d["emotions"].items()
                  if got != want.split("#")[0]]  # fmt: skip
    return lines


CLASSES = (
    FACECAST_OT_build_character,
    FACECAST_OT_attach_board,
    FACECAST_OT_load_take,
    FACECAST_OT_live_start,
    FACECAST_OT_live_stop,
    FACECAST_OT_calibrate_neutral,
    FACECAST_OT_record_start,
    FACECAST_OT_record_stop,
    FACECAST_OT_simplify,
    FACECAST_OT_resolve,
    FACECAST_OT_store_row,
    FACECAST_OT_solve_mapping,
    FACECAST_OT_gesticon_search,
    FACECAST_OT_gesticon_insert,
    FACECAST_OT_gesticon_save,
    FACECAST_OT_render,
    FACECAST_OT_judge,
)
