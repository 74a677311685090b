"""Render a take to video: frames through Blender's renderer, encoded by the ffmpeg binary of
``imageio-ffmpeg`` (so no Blender build option matters), optionally beside the performer's video
— the paper's *rendered* stimuli."""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

import bpy
import numpy as np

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
        raise RuntimeError(f"unknown render engine {name!r} (workbench, eevee or cycles)")
    for w in wanted:
        try:
            scene.render.engine = w
            return w
        except TypeError:  # not an engine of this Blender
            continue
    raise RuntimeError(f"render engine {name} is not available in this Blender")


def _tagged(tag: str):
    return next((o for o in bpy.data.objects if o.get(character.TAG) == tag), None)


def frame_face(scene, body=None) -> None:
    """A camera looking at the face (from the front, slightly above) and a key light."""
    body = body or _tagged("body")
    cam = _tagged(CAMERA_TAG)
    if cam is None:
        cam = bpy.data.objects.new("facecast_camera", bpy.data.cameras.new("facecast_camera"))
        cam[character.TAG] = CAMERA_TAG
        scene.collection.objects.link(cam)
    light = _tagged(LIGHT_TAG)
    if light is None:
        data = bpy.data.lights.new("facecast_key", "SUN")
        data.energy = 3.0
        light = bpy.data.objects.new("facecast_key", data)
        light[character.TAG] = LIGHT_TAG
        scene.collection.objects.link(light)
        light.rotation_euler = (0.9, 0.0, 0.5)
    z = 1.62
    if body is not None:
        co = np.empty(len(body.data.vertices) * 3, np.float32)
        body.data.vertices.foreach_get("co", co)
        z = float(co[2::3].max()) + body.matrix_world.translation.z - 0.14
    cam.location = (0.0, -1.0, z)
    cam.rotation_euler = (1.5708, 0.0, 0.0)
    cam.data.lens = 85
    scene.camera = cam
    if scene.world is None:
        scene.world = bpy.data.worlds.new("facecast")
    scene.world.color = (0.05, 0.05, 0.06)
    scene.display.shading.color_type = "VERTEX"  # Workbench shows the painted colours


def render_frames(scene, folder: Path, engine: str, size=(640, 480), frames=None) -> list[Path]:
    """Render ``frames`` (default: the scene range) as PNG into ``folder``; returns the files."""
    set_engine(scene, engine)
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    if engine == "workbench":  # the painted skin, brows, lips and eyes (colour attributes)
        scene.display.shading.color_type = "VERTEX"
    if engine == "cycles":
        scene.cycles.samples = 16
        scene.cycles.device = "CPU"
    if scene.camera is None:
        frame_face(scene)
    frames = frames if frames is not None else range(scene.frame_start, scene.frame_end + 1)
    out = []
    for i, f in enumerate(frames):
        scene.frame_set(f)
        path = folder / f"frame_{i:06d}.png"
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        out.append(path)
    return out


def encode(folder: Path, fps: float, output: Path, side_video: str | None = None) -> Path:
    """PNG frames → H.264 MP4, beside ``side_video`` (scaled to the same height) when given."""
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    cmd = [exe, "-y", "-loglevel", "error", "-framerate", f"{fps:g}"]
    cmd += ["-i", str(folder / "frame_%06d.png")]
    if side_video:
        cmd += ["-i", side_video, "-filter_complex",
                "[1:v][0:v]scale2ref=oh*mdar:ih[perf][face];[perf][face]hstack=inputs=2,"
                "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-shortest"]  # fmt: skip
    else:
        cmd += ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]
    cmd += ["-c:v", "libx264", "-pix_fmt", "yuv420p", str(output)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"ffmpeg failed: {proc.stderr.strip()[-500:]}")
    return output


def render_video(
    scene, output: str, engine: str = "workbench", size=(640, 480), side_video: str | None = None
) -> Path:
    """Render the scene range to ``output`` (.mp4)."""
    out = Path(output)
    if not out.parent.is_dir():
        raise RuntimeError(f"{out.parent}: the output folder does not exist")
    part = out.with_name(f".{out.name}.part{out.suffix}")
    try:
        with tempfile.TemporaryDirectory(prefix="facecast-render-") as tmp:
            render_frames(scene, Path(tmp), engine, size)
            encode(Path(tmp), scene.render.fps / scene.render.fps_base, part, side_video)
        os.replace(part, out)  # nothing half-written under the final name
    finally:
        part.unlink(missing_ok=True)
    return out
