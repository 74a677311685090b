"""Render a take to video: frames through Blender's renderer, encoded as H.264 MP4 by the ffmpeg
binary of ``imageio-ffmpeg`` where it is installed (the command line's bpy environments: the
judge's figures were measured on its encoding), else by Blender's own FFmpeg output (the
extension zip carries no ffmpeg binary); optionally beside the performer's video — the paper's
*rendered* stimuli (that needs ``imageio-ffmpeg``)."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from facecast.errors import FacecastError
from facecast.video import encode_frames

from . import character

#: Scene objects the renderer adds, tagged so a second render reuses them.
CAMERA_TAG = "camera"
LIGHT_TAG = "light"


def set_engine(scene, name: str) -> str:
    """Select ``workbench``, ``eevee`` or ``cycles`` under this version's identifier."""
    wanted = {
        "workbench": ["BLENDER_WORKBENCH"],
        "eevee": ["BLENDER_EEVEE_NEXT", "BLENDER_EEVEE"],  # 4.2–4.5, then 5.x
        "cycles": ["CYCLES"],
    }.get(name)
    if wanted is None:
        raise FacecastError(f"unknown render engine {name!r} (workbench, eevee or cycles)")
    for w in wanted:
        try:
            scene.render.engine = w
            return w
        except TypeError:  # not an engine of this Blender
            continue
    raise FacecastError(f"render engine {name} is not available in this Blender")


def _tagged(tag: str):
    return next((o for o in bpy.data.objects if o.get(character.TAG) == tag), None)


#: Portrait framing: the visible height (m) around the face, from above the crown to below the
#: chin, seen from this distance (m) in front of the eyes; and the three area lights (name,
#: energy in W, location relative to the face centre, size in m).
PORTRAIT_HEIGHT = 0.27
PORTRAIT_DISTANCE = 1.2
LIGHTS = (  # with the grey world's light, the skin renders at its painted tone (Cycles, EEVEE)
    ("facecast_key", 9.0, (-0.55, -0.75, 0.45), 0.45),
    ("facecast_fill", 3.0, (0.7, -0.6, 0.05), 0.8),
    ("facecast_rim", 5.0, (0.35, 0.55, 0.35), 0.3),
)
#: The mouth light: a small point light (W, radius in m) inside the mouth, following the head,
#: for the light a real open mouth lets in and bounces (EEVEE, Cycles; without it an open mouth
#: rendered nearly black). The face's outer surfaces turn away from it, so it lights only the
#: inside of the mouth, the teeth and the inner lips.
MOUTH_LIGHT = ("facecast_mouth", 0.012, 0.005)
#: Workbench's cavity shading: screen-space curvature with the creases (valleys) darkened 1.5×
#: and the ridges not lit, so the lids, the lip line, the nostrils and the brows' edges are drawn.
#: Beside world-space cavity the judge reads fear as fear on the demo and held-out takes and
#: follows the eyes closer, for a little mean r (README, "The judge"), and a frame renders in
#: about 0.85 of the time (``benchmarks/blender.py``).
CAVITY = ("SCREEN", 0.0, 1.5)  # kind, ridge factor, valley factor


def _face_box(body) -> tuple[float, float, float]:
    """(x, y front, z centre) of the face: between the crown and the chin, at the eyes' depth."""
    if body is None:
        return 0.0, -0.08, 1.55
    eyes = [o for o in bpy.data.objects if str(o.get(character.TAG, "")).startswith("eye_")]
    co = np.empty(len(body.data.vertices) * 3, np.float32)
    body.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3) + np.asarray(body.matrix_world.translation, np.float32)
    top = float(co[:, 2].max())
    if eyes:  # the eyeballs' centres (their meshes are in head space, the origin is not)
        c = [o.matrix_world @ _box_centre(o) for o in eyes]
        ez, ey = float(np.mean([v.z for v in c])), float(np.mean([v.y for v in c]))
    else:  # no eyes: the usual proportions (eyes halfway down the head)
        ez, ey = top - 0.115, float(co[:, 1].min())
    chin = ez - 1.05 * (top - ez)
    return 0.0, ey, (top + chin) / 2 - 0.01


def _box_centre(ob):
    from mathutils import Vector

    return sum((Vector(b) for b in ob.bound_box), Vector()) / 8.0


def _light(scene, name: str, energy: float, where, size: float, aim):
    ob = _new_light(scene, name, "AREA")
    ob.data.energy, ob.data.size = energy, size
    ob.location = where
    ob.rotation_euler = (aim - ob.location).to_track_quat("-Z", "Y").to_euler()
    return ob


def _new_light(scene, name: str, kind: str):
    """The tagged light ``name``, made (of ``kind``) if the scene has none yet."""
    ob = next((o for o in bpy.data.objects if o.get(character.TAG) == f"{LIGHT_TAG}:{name}"), None)
    if ob is None:
        data = bpy.data.lights.new(name, kind)
        ob = bpy.data.objects.new(name, data)
        ob[character.TAG] = f"{LIGHT_TAG}:{name}"
        scene.collection.objects.link(ob)
    return ob


def _mouth_light(scene, body) -> None:
    """The point light inside the mouth (:data:`MOUTH_LIGHT`), parented to the head bone so it
    stays in the mouth when the head turns; nothing for a body without its position."""
    from mathutils import Matrix

    if body is None:
        return
    where, arm, bone = body.get(character.MOUTH_LIGHT_KEY), body.parent, body.get(
        character.HEAD_BONE_KEY, "")  # fmt: skip
    if where is None or arm is None or bone not in arm.data.bones:
        return
    name, energy, radius = MOUTH_LIGHT
    ob = _new_light(scene, name, "POINT")
    ob.data.energy, ob.data.shadow_soft_size = energy, radius
    ob.parent, ob.parent_type, ob.parent_bone = arm, "BONE", bone
    # at its place in the rest pose, whatever pose the scene is in (parenting is to the tail)
    rest = arm.matrix_world @ arm.data.bones[bone].matrix_local
    ob.matrix_parent_inverse = (rest @ Matrix.Translation((0.0, arm.data.bones[bone].length,
                                                           0.0))).inverted()  # fmt: skip
    ob.matrix_basis = body.matrix_world @ Matrix.Translation(tuple(where))


def frame_face(scene, body=None) -> None:
    """A portrait camera on the face (eye level, the head filling the frame), key, fill and rim
    area lights, the mouth light (:data:`MOUTH_LIGHT`), and a neutral grey background;
    Workbench shows the painted colours with studio light and :data:`CAVITY` shading, in the
    render and in the Solid mode of every 3D viewport (the animator's view of the `.blend` and
    the extension's scene, where Blender's default shows one flat material colour), each looking
    through the portrait camera. Calling it again re-frames (the objects are reused)."""
    from mathutils import Vector

    body = body or _tagged("body")
    cam = _tagged(CAMERA_TAG)
    if cam is None:
        cam = bpy.data.objects.new("facecast_camera", bpy.data.cameras.new("facecast_camera"))
        cam[character.TAG] = CAMERA_TAG
        scene.collection.objects.link(cam)
    x, y, z = _face_box(body)
    centre = Vector((x, y, z))
    cam.location = (x, y - PORTRAIT_DISTANCE, z)
    cam.rotation_euler = (1.5708, 0.0, 0.0)
    cam.data.sensor_fit = "VERTICAL"
    cam.data.sensor_height = 24.0
    cam.data.lens = cam.data.sensor_height * PORTRAIT_DISTANCE / PORTRAIT_HEIGHT
    scene.camera = cam
    for name, energy, offset, size in LIGHTS:
        _light(scene, name, energy, centre + Vector(offset), size, centre)
    _mouth_light(scene, body)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("facecast")
    scene.world.color = (0.18, 0.18, 0.18)
    scene.display.shading.light = "STUDIO"
    views = [
        space
        for screen in bpy.data.screens
        for area in screen.areas
        for space in area.spaces
        if space.type == "VIEW_3D"
    ]
    for space in views:  # the animator sees the face as rendered, through the portrait camera
        if space.region_3d is not None:
            space.region_3d.view_perspective = "CAMERA"
    kind, ridge, valley = CAVITY
    for shading in (scene.display.shading, *(space.shading for space in views)):
        shading.color_type = "VERTEX"  # Workbench shows the painted colours
        shading.show_cavity = True
        shading.cavity_type = kind
        shading.curvature_ridge_factor, shading.curvature_valley_factor = ridge, valley


#: The render's size that Build Character gives the scene (the command line's default); the
#: extension's Render Video renders at the scene's output size (Output Properties).
PORTRAIT_SIZE = (640, 480)


def output_size(scene) -> tuple[int, int]:
    """The scene's output size in pixels: its resolution scaled by its percentage."""
    r = scene.render
    pct = r.resolution_percentage
    return r.resolution_x * pct // 100, r.resolution_y * pct // 100


def set_samples(scene, engine: str, samples: int | None) -> None:
    """Anti-aliasing samples per frame (``facecast.app.SAMPLES``; None: the engine's default)."""
    from facecast.app import render_samples

    n = render_samples(engine, samples)
    if engine == "workbench":
        scene.display.render_aa = {0: "OFF", 1: "FXAA"}.get(n, str(n))
    elif engine == "eevee":
        scene.eevee.taa_render_samples = n
    else:
        scene.cycles.samples = n


def render_frames(
    scene, folder: Path, engine: str, size=(640, 480), frames=None, progress=None, samples=None
) -> list[Path]:
    """Render ``frames`` (default: the scene range) as PNG into ``folder``; returns the files.
    ``progress(done, total)`` is called after each frame; ``samples`` as :func:`set_samples`."""
    set_engine(scene, engine)
    set_samples(scene, engine, samples)
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    if engine == "workbench":  # the painted skin, brows, lips and eyes (colour attributes)
        scene.display.shading.color_type = "VERTEX"
    if engine == "cycles":
        scene.cycles.device = "CPU"
    if scene.camera is None:
        frame_face(scene)
    frames = list(frames if frames is not None else range(scene.frame_start, scene.frame_end + 1))
    out = []
    for i, f in enumerate(frames):
        scene.frame_set(f)
        path = folder / f"frame_{i:06d}.png"
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        out.append(path)
        if progress is not None:
            progress(i + 1, len(frames))
    return out


def _is_sequence_folder(folder: Path) -> bool:
    """An empty folder or one holding only an earlier render's ``frame_*.png``."""
    return all(p.is_file() and p.name.startswith("frame_") and p.suffix == ".png"
               for p in folder.iterdir())  # fmt: skip


def render_sequence(scene, folder: str, engine: str = "workbench", size=(640, 480),
                    progress=None, samples=None, frames=None) -> Path:  # fmt: skip
    """Render the scene range (or ``frames``) as ``folder/frame_000000.png`` … (frame 0 is the
    range's first).
    The frames are written beside ``folder`` and moved in when all are done, so a failed render
    leaves no partial sequence; an existing ``folder`` is replaced only when it holds nothing
    but an earlier sequence."""
    out = Path(folder)
    if not out.parent.is_dir():
        raise FacecastError(f"{out.parent}: the output folder does not exist")
    if out.exists() and not (out.is_dir() and _is_sequence_folder(out)):
        raise FacecastError(f"{out}: exists and is not an earlier frame sequence; not replaced")
    part = out.with_name(f".{out.name}.part")
    shutil.rmtree(part, ignore_errors=True)
    part.mkdir()
    try:
        render_frames(scene, part, engine, size, frames, progress=progress, samples=samples)
        if out.exists():
            shutil.rmtree(out)
        os.replace(part, out)
    finally:
        shutil.rmtree(part, ignore_errors=True)
    return out


def has_ffmpeg() -> bool:
    """Whether this Blender writes movies itself (its FFmpeg output)."""
    formats = bpy.types.ImageFormatSettings.bl_rna.properties["file_format"].enum_items
    return "FFMPEG" in formats.keys()


def _imageio_ffmpeg() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


#: who encodes a video: ``ffmpeg`` (imageio-ffmpeg's binary, from PNG frames), ``blender``
#: (Blender's FFmpeg output), or ``auto``: the first where it is installed, else the second
ENCODERS = ("auto", "ffmpeg", "blender")


class VideoRender:
    """One render of the scene range to an MP4, in steps. :meth:`start` launches Blender's
    animation render: with ``invoke``, as the interface's render job (Blender stays live, shows
    the job's progress in its status bar and stops it at Esc) and returns at once; else it
    returns when every frame is done. :meth:`finish` once it has ended, :meth:`close` always
    (:meth:`run`: the three in one call).
    ``progress(done, total)`` is called after each frame; :attr:`done`, :attr:`total` and
    :meth:`seconds_left` are for a caller that polls.

    The frames go to Blender's FFmpeg output (``encoder`` ``blender``), or as PNG into a
    temporary folder for imageio-ffmpeg's binary (``ffmpeg``, the only one that puts a video
    beside); the MP4 is written beside ``output`` and moved in when every frame is there, so a
    failed or stopped render leaves nothing under its name, and the scene's output settings are
    restored."""

    def __init__(
        self, scene, output: str, engine: str = "workbench", size=(640, 480),
        side_video: str | None = None, progress=None, samples=None, encoder: str = "auto",
    ) -> None:  # fmt: skip
        out = Path(output)
        if not out.parent.is_dir():
            raise FacecastError(f"{out.parent}: the output folder does not exist")
        if encoder not in ENCODERS:
            raise FacecastError(f"unknown encoder {encoder!r} ({', '.join(ENCODERS)})")
        if encoder == "auto":
            encoder = "ffmpeg" if side_video or _imageio_ffmpeg() or not has_ffmpeg() else "blender"
        if encoder == "ffmpeg" and not _imageio_ffmpeg():
            why = "beside a video " if side_video else ""
            raise FacecastError(f"rendering {why}needs imageio-ffmpeg (pip install imageio-ffmpeg)")
        if encoder == "blender" and (side_video or not has_ffmpeg()):
            why = "cannot put a video beside" if side_video else "has no FFmpeg output"
            raise FacecastError(f"this Blender {why}: install imageio-ffmpeg")
        self.own = encoder == "blender"
        if self.own and (size[0] % 2 or size[1] % 2):
            raise FacecastError(f"H.264 needs an even width and height (not {size[0]}x{size[1]})")
        self.scene, self.out, self.engine, self.size = scene, out, engine, tuple(size)
        self.side_video, self.samples, self._progress = side_video, samples, progress
        self.part = out.with_name(f".{out.name}.part{out.suffix}")
        self.total = scene.frame_end - scene.frame_start + 1
        self.times: list[float] = []  # seconds from the start to the end of each frame
        self._tmp: Path | None = None
        self._saved = None
        self._t0 = 0.0

    @property
    def done(self) -> int:
        return len(self.times)

    def seconds_left(self) -> float | None:
        """The time the frames still to render will take at the pace so far (None before the
        first frame)."""
        if not self.times:
            return None
        return self.times[-1] / len(self.times) * (self.total - len(self.times))

    @staticmethod
    def running() -> bool:
        """Whether Blender's render job is still running (after ``start(invoke=True)``)."""
        return bpy.app.is_job_running("RENDER")

    def start(self, invoke: bool = False) -> None:
        scene = self.scene
        set_engine(scene, self.engine)
        set_samples(scene, self.engine, self.samples)
        if scene.camera is None:
            frame_face(scene)
        r, im = scene.render, scene.render.image_settings
        media = getattr(im, "media_type", None)  # 5.0: a video is a media type of its own
        self._saved = (r.resolution_x, r.resolution_y, r.resolution_percentage, r.filepath,
                       r.use_file_extension, im.file_format, media)  # fmt: skip
        r.resolution_x, r.resolution_y = self.size
        r.resolution_percentage = 100
        if self.engine == "workbench":  # the painted skin, brows, lips and eyes (colour attributes)
            scene.display.shading.color_type = "VERTEX"
        if self.engine == "cycles":
            scene.cycles.device = "CPU"
        if self.own:
            if media is not None:
                im.media_type = "VIDEO"
            im.file_format = "FFMPEG"
            ff = r.ffmpeg
            ff.format, ff.codec = "MPEG4", "H264"
            ff.constant_rate_factor, ff.ffmpeg_preset = "HIGH", "GOOD"
            ff.audio_codec = "NONE"
            r.filepath, r.use_file_extension = str(self.part), False
        else:
            if media is not None:
                im.media_type = "IMAGE"
            im.file_format = "PNG"
            self._tmp = Path(tempfile.mkdtemp(prefix="facecast-render-"))
            r.filepath, r.use_file_extension = str(self._tmp / "frame_######"), True
        bpy.app.handlers.render_post.append(self._after_frame)
        self._t0 = time.monotonic()
        bpy.ops.render.render("INVOKE_DEFAULT" if invoke else "EXEC_DEFAULT", animation=True)

    def _after_frame(self, *_) -> None:
        self.times.append(time.monotonic() - self._t0)
        if self._progress is not None:
            self._progress(len(self.times), self.total)

    def finish(self) -> Path:
        """The MP4 under its name, once the render has ended; raises if a frame is missing (the
        render failed or was stopped)."""
        self._restore()
        frames = [] if self._tmp is None else sorted(self._tmp.glob("frame_*.png"))
        made = self.part.exists() if self.own else len(frames) == self.total
        if self.done != self.total or not made:
            raise FacecastError(f"{self.out}: the render stopped after {self.done} of "
                                f"{self.total} frames; nothing was written")  # fmt: skip
        if not self.own:
            scene = self.scene
            encode_frames(frames, scene.render.fps / scene.render.fps_base, self.part,
                          self.side_video)  # fmt: skip
        os.replace(self.part, self.out)  # nothing half-written under the final name
        return self.out

    def run(self) -> Path:
        """Start, wait for and finish the render (then close it): the MP4 under its name."""
        try:
            self.start()
            return self.finish()
        finally:
            self.close()

    def close(self) -> None:
        """The scene's settings back, the frames and any partial MP4 removed (again is harmless)."""
        self._restore()
        self.part.unlink(missing_ok=True)
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def _restore(self) -> None:
        if self._after_frame in bpy.app.handlers.render_post:  # one left keeps Blender running
            bpy.app.handlers.render_post.remove(self._after_frame)
        if self._saved is None:
            return
        r, im = self.scene.render, self.scene.render.image_settings
        *saved, media = self._saved
        if media is not None:
            im.media_type = media
        (r.resolution_x, r.resolution_y, r.resolution_percentage, r.filepath,
         r.use_file_extension, im.file_format) = saved  # fmt: skip
        self._saved = None


def render_video(
    scene, output: str, engine: str = "workbench", size=(640, 480), side_video: str | None = None,
    progress=None, samples=None, encoder: str = "auto",
) -> Path:  # fmt: skip
    """Render the scene range to ``output`` (.mp4) and return when it is written (the steps of
    :class:`VideoRender`, which takes the same arguments); ``encoder`` one of :data:`ENCODERS`
    (a side video needs ``ffmpeg``)."""
    return VideoRender(scene, output, engine, size, side_video, progress, samples, encoder).run()
