"""Headless jobs for ``facecast blend`` and ``facecast render`` (run under the bpy wheel).

``python -m facecast_blender.headless`` reads a JSON job on stdin — ``{"take", "blend",
"export", "render", "frames_dir", "still", "stills", "engine", "samples", "encoder", "size",
"side_video", "assets", "direct", "gaze"}`` — builds the character with its face board, puts
the take on it (capture layer + edit layers) and writes the ``.blend``, an FBX or USD file
(:mod:`.interchange`), the video, a PNG sequence and/or stills. With ``direct`` the face shapes
are keyed from the take's tracker weights instead of being driven by the board (head and eyes
still follow the board); ``gaze`` is ``rotation`` or ``target``; ``samples`` the anti-aliasing
samples (``facecast.app.SAMPLES``); ``encoder`` who writes the MP4 (``render.ENCODERS``). While
rendering it prints a progress line per frame (``facecast.blenderjob.PROGRESS``); at the end one
JSON line with what it wrote, or one line ``error: …`` and exits 1.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import bpy

from facecast.errors import FacecastError

from . import animate, character, render


def _baked(path: str):
    from facecast.takes import load_take

    take = load_take(path)
    if take.curves is None:
        raise FacecastError(f"{path}: the take has no curves yet: run facecast bake first")
    return take


def _build(job: dict, take):
    """A new scene with the character and the face board of ``take``'s rig."""
    from facecast.character import FaceModel
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = load_rig(take.curves.meta.get("rig", "mhx-panel"))
    extra = ()
    if job.get("direct"):
        from facecast.channels import get_schema

        extra = get_schema("arkit52").channels
    model = FaceModel.load(job.get("assets"))
    body, arm = character.build_character(character_scene(model, rig, extra))
    return bpy.context.scene, body, arm


def _put(job: dict, scene, body, arm, take, path: str) -> None:
    animate.put_take(scene, arm, take, Path(path).stem, job.get("gaze") or "rotation")
    if job.get("direct"):  # the tracker's weights on the shapes, bypassing mapping and rig
        from facecast.anim.bake import bake_direct

        frames, values, names = bake_direct(take, take.curves.fps)
        animate.key_shapes_directly(body, frames, values, names, Path(path).stem)


def run(job: dict) -> dict:
    if job.get("parts"):
        return run_parts(job)
    take = _baked(job["take"])
    scene, body, arm = _build(job, take)
    _put(job, scene, body, arm, take, job["take"])
    render.frame_face(scene, body)
    engine = job.get("engine", "workbench")
    size = tuple(job.get("size") or (640, 480))
    samples = job.get("samples")
    out: dict = {"frames": scene.frame_end - scene.frame_start + 1, "fps": scene.render.fps}
    if job.get("blend"):
        path = Path(job["blend"])
        if not path.parent.is_dir():
            raise FacecastError(f"{path}: the output folder does not exist")
        part = path.with_name(f".{path.name}.part.blend")
        bpy.ops.wm.save_as_mainfile(filepath=str(part), check_existing=False, compress=True)
        part.replace(path)
        out["blend"] = str(path)
    if job.get("export"):  # FBX or USD (the scene's drivers baked to keys first)
        from . import interchange

        out.update(interchange.export(scene, body, arm, job["export"], take.timecode))
    if job.get("render"):
        t = time.perf_counter()
        video = render.render_video(scene, job["render"], engine, size, job.get("side_video"),
                                    _progress, samples, job.get("encoder", "auto"))  # fmt: skip
        out.update(video=str(video), render_s=time.perf_counter() - t)
    if job.get("frames_dir"):  # a PNG sequence
        t = time.perf_counter()
        folder = render.render_sequence(scene, job["frames_dir"], engine, size, _progress,
                                        samples)  # fmt: skip
        out.update(frames_dir=str(folder), render_s=time.perf_counter() - t)
    with tempfile.TemporaryDirectory() as tmp:
        # frames as PNG: "still" (at "still_frame", default the middle) and "stills",
        # [[frame, path], …] of one scene (the README's pictures)
        stills = [[f, str(p)] for f, p in job.get("stills") or []]
        if job.get("still"):
            stills.append([job.get("still_frame", scene.frame_end // 2), job["still"]])
            out["still"] = job["still"]
        for frame, dest in stills:
            [png] = render.render_frames(scene, Path(tmp), engine, size, [int(frame)],
                                         samples=samples)  # fmt: skip
            shutil.copyfile(png, dest)
        if job.get("stills"):
            out["stills"] = [dest for _, dest in job["stills"]]
        if job.get("frames_only"):  # render speed: N frames, no video (benchmarks)
            n = int(job["frames_only"])
            render.render_frames(scene, Path(tmp), engine, size, range(1), samples=samples)
            t = time.perf_counter()  # the first frame (shader compilation, BVH) is not timed
            render.render_frames(scene, Path(tmp), engine, size, range(n), samples=samples)
            out.update(render_frames=n, render_s=time.perf_counter() - t)
    return out


def run_parts(job: dict) -> dict:
    """Frame ranges of several takes (``parts``: ``take``, ``frames_dir``, ``frame_range``),
    each as a PNG sequence, on one character built once: a batch's render task, which would
    otherwise start Blender and build the face once per take. Between takes the board's
    animation is removed and its rest pose put back, so each take renders as it would alone."""
    engine = job.get("engine", "workbench")
    size = tuple(job.get("size") or (640, 480))
    built = None
    out = []
    for part in job["parts"]:
        take = _baked(part["take"])
        rig = take.curves.meta.get("rig", "mhx-panel")
        if built is None:
            scene, body, arm = _build(job, take)
            rest, current = animate.rest_pose(arm), scene.frame_current
            built = rig
        elif rig != built:
            raise FacecastError(f"{part['take']}: rig {rig!r}, not {built!r} as the task's first "
                                "take: one render task renders takes of one rig")  # fmt: skip
        else:
            animate.clear_take(arm, body, rest)
            scene.frame_set(current)  # where a new scene stands, as for a take alone
        _put(job, scene, body, arm, take, part["take"])
        render.frame_face(scene, body)  # framed on this take, as it is alone
        first, last = part["frame_range"]
        if last > scene.frame_end or first < 0 or last < first:
            raise FacecastError(f"{part['take']}: frames {first}-{last} are not within the "
                                f"take's 0-{scene.frame_end}")  # fmt: skip
        folder = render.render_sequence(scene, part["frames_dir"], engine, size, None,
                                        job.get("samples"), range(first, last + 1))  # fmt: skip
        out.append({"take": part["take"], "frames_dir": str(folder), "frames": last - first + 1})
    return {"parts": out}


def _progress(done: int, total: int) -> None:
    """One line per rendered frame for the caller (``facecast.blenderjob``) to show."""
    from facecast.blenderjob import progress_line

    print(progress_line(done, total), flush=True)


def main() -> int:
    from facecast.blenderjob import exit_with_parent

    try:
        job = json.load(sys.stdin)
        if isinstance(job, dict) and isinstance(job.get("parent"), int):
            exit_with_parent(job["parent"])  # a killed batch worker's Blender stops with it
        result = run(job)
    except (FacecastError, OSError) as e:  # one clear line for the CLI; nothing half-written
        print(f"error: {e}")
        return 1
    except Exception as e:  # a bug: its traceback on stderr, and a line saying so
        import traceback

        traceback.print_exc()
        print(f"error: internal error in the Blender job ({type(e).__name__}: {e}); "
              "Blender's traceback is above")  # fmt: skip
        return 1
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
