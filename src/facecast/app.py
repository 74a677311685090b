"""The services layer: what the command line and the Blender extension both do, one call each.

The CLI (``facecast.cli``) and the extension (``blender/facecast_blender``) parse their input,
call one of these and show the result; neither chains core calls of its own.

- :func:`finish_recording` — stop a live session's recording, bake the take, and optionally
  punch it into another take's range and region (the extension's *Stop Recording*);
- :func:`resolve_take` — re-bake a take with another mapping, its edit layers kept (the
  extension's *Re-solve*, ``facecast bake -m``);
- :func:`blend_take` and :func:`render_take` — a take (or any frame file) as a ``.blend`` or a
  rendered video through the bpy wheel (``facecast blend``, ``facecast render``, the demo);
- :func:`judge_render` — the judge on a rendered video, in this Python or in another one that
  has MediaPipe (the extension's *Judge Video*; ``facecast eval retrack``);
- the rest of the authoring and capture calls are already single calls:
  :func:`facecast.pipeline.bake_take`, :func:`~facecast.pipeline.simplify_take`,
  :func:`facecast.pipeline.retarget_file`, :func:`facecast.sources.record.record`,
  :func:`facecast.sources.transport.send_frames`, :func:`facecast.demo.run.run_demo`.
"""

from __future__ import annotations

import os
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from facecast.errors import FacecastError

__all__ = [
    "ENGINES",
    "GAZE_MODES",
    "SAMPLES",
    "Punch",
    "blend_take",
    "finish_recording",
    "judge_render",
    "render_take",
    "resolve_take",
]

#: render engines: name → what it is (the CLI's --engine, the extension's menu)
ENGINES = {
    "workbench": "Fast preview render",
    "eevee": "Real-time engine (slow headless)",
    "cycles": "Path tracer (CPU)",
}
#: anti-aliasing samples per frame, per engine: (the counts it takes, None for any from 1; its
#: default). Workbench's cost grows with them (320x240 here: 0.10 s a frame with none, 0.15 s
#: with FXAA, 0.35 s with 8; 640x480: 2.6 frames/s with 8, 4.1 with 5, 7.5 with FXAA); 0 is
#: none and 1 is FXAA, one sample smoothed. Its default, 5, reads to the judge as 8 did (the
#: README's judge section, 2026-12-22) at 1.5x the speed
SAMPLES = {
    "workbench": ((0, 1, 5, 8, 11, 16, 32), 5),
    "eevee": (None, 64),
    "cycles": (None, 16),
}


def render_samples(engine: str, samples: int | None) -> int:
    """``samples`` checked for ``engine``, or the engine's default for None."""
    allowed, default = SAMPLES[engine]
    if samples is None:
        return default
    if (allowed is None and samples < 1) or (allowed is not None and samples not in allowed):
        takes = ("a count from 1" if allowed is None
                 else f"one of {', '.join(map(str, allowed[:-1]))} or {allowed[-1]}")  # fmt: skip
        raise FacecastError(f"--samples for {engine} must be {takes} (not {samples})")
    return samples


#: how the eyes follow a take: name → what it does (--gaze, the extension's menu)
GAZE_MODES = {
    "rotation": "Each eye bone turns by the tracker's eye angles",
    "target": "Both eyes aim at a Gaze bone in front of the face (MHX rig)",
}


@dataclass(frozen=True)
class Punch:
    """Where a new recording goes into an existing take: frames ``start``–``end`` of ``take``,
    one ``region`` (None: the whole face), crossfaded over ``blend`` frames at both ends."""

    take: str | os.PathLike
    start: int
    end: int
    region: str | None = None
    blend: int = 5


def finish_recording(
    session,
    path: str | os.PathLike,
    fps: float,
    mapping: str,
    rig: str | None = None,
    punch: Punch | None = None,
) -> Path:
    """Stop ``session``'s recording (a :class:`facecast.live.LiveSession` recording into
    ``path``), bake the new take at ``fps`` with ``mapping``; with ``punch``, replace that range
    and region of the punched take by it (undoable with ``facecast edit undo``). Returns the take
    to show: the new one, or the punched one."""
    from facecast.anim.edit import History, punch_in
    from facecast.pipeline import bake_take
    from facecast.takes import load_take

    session.stop_recording()
    path = Path(path)
    new = bake_take(path, fps=fps, mapping=mapping, rig=rig)
    if punch is None:
        return path
    target = Path(punch.take)
    merged = punch_in(load_take(target), new, punch.start, punch.end, punch.region, punch.blend)
    return History(target).apply(merged)


def resolve_take(
    path: str | os.PathLike, mapping: str, fps: float = 30.0, rig: str | None = None
) -> Path:
    """Bake ``path``'s raw frames again with ``mapping``; the edit layers are kept and re-applied
    over the new capture, and the change is undoable (:func:`facecast.pipeline.bake_take`)."""
    from facecast.pipeline import bake_take

    bake_take(path, fps, mapping, rig)
    return Path(path)


@contextmanager
def _baked_path(take: str | os.PathLike) -> Iterator[str]:
    """The path of a baked take for a Blender job: the take itself, or a temporary one baked in
    memory from any other frame file (:func:`facecast.pipeline.baked_take`)."""
    take = Path(take)
    if not take.exists():
        raise FacecastError("no such take", file=str(take))
    from facecast.formats import TAKE_SUFFIXES
    from facecast.pipeline import baked_take

    if take.suffix.lower() in TAKE_SUFFIXES:
        yield str(take.resolve())
        return

    with tempfile.TemporaryDirectory() as tmp:
        yield str(baked_take(take).save(Path(tmp) / f"{take.stem}.fctake"))


def blend_take(
    take: str | os.PathLike,
    output: str | os.PathLike,
    assets: str | None = None,
    direct: bool = False,
    gaze: str = "rotation",
) -> dict:
    """Write ``output`` (.blend): the character, its face board and the take (capture track,
    edit action, layer tracks). Returns the job's result (``frames``, ``fps``, ``blend``)."""
    from facecast.blenderjob import run_job

    with _baked_path(take) as path:
        return run_job({"take": path, "blend": str(Path(output).resolve()), "assets": assets,
                        "direct": direct, "gaze": gaze})  # fmt: skip


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise FacecastError(f"unknown render engine {engine!r} ({', '.join(ENGINES)})")


def render_take(
    take: str | os.PathLike,
    output: str | os.PathLike,
    engine: str = "workbench",
    size: tuple[int, int] = (640, 480),
    side_video: str | os.PathLike | None = None,
    assets: str | None = None,
    direct: bool = False,
    gaze: str = "rotation",
    progress: Callable[[int, int], None] | None = None,
    blend: str | os.PathLike | None = None,
    samples: int | None = None,
) -> dict:
    """Render the take on the character: an ``.mp4`` (encoded by ffmpeg, optionally beside
    ``side_video``) or, for a folder, a PNG sequence; with ``blend``, the same Blender run also
    writes that ``.blend``. ``samples``: anti-aliasing samples (:data:`SAMPLES`; None, the
    engine's default). Returns the job's result (``frames``, ``fps``, ``render_s``, ``video``
    or ``frames_dir``, ``blend``); ``progress(done, total)`` per frame. Frame ranges of takes
    are :func:`render_parts`."""
    from facecast.blenderjob import run_job

    _check_engine(engine)
    output = Path(output)
    sequence = output.suffix == "" or output.is_dir()
    job = {
        ("frames_dir" if sequence else "render"): str(output.resolve()),
        "engine": engine,
        "samples": render_samples(engine, samples),
        "size": [int(size[0]), int(size[1])],
        "side_video": str(Path(side_video).resolve()) if side_video else None,
        "assets": assets,
        "direct": direct,
        "gaze": gaze,
    }
    if blend is not None:
        job["blend"] = str(Path(blend).resolve())
    with _baked_path(take) as path:
        return run_job({**job, "take": path}, progress=progress)


def render_parts(
    parts: list[tuple[str | os.PathLike, str | os.PathLike, tuple[int, int]]],
    engine: str = "workbench",
    size: tuple[int, int] = (640, 480),
    samples: int | None = None,
    direct: bool = False,
    gaze: str = "rotation",
    assets: str | None = None,
) -> dict:
    """Render frame ranges of several baked takes of one rig, ``[(take, folder, (first,
    last)), …]``, each as a PNG sequence in its folder, in one Blender run (the character is
    built once): a batch's render task. Returns the job's result (``parts``)."""
    from facecast.blenderjob import run_job
    from facecast.formats import TAKE_SUFFIXES

    _check_engine(engine)
    job_parts = []
    for take, folder, (first, last) in parts:
        if Path(take).suffix.lower() not in TAKE_SUFFIXES:
            raise FacecastError("a render part is a baked take (.fctake)", file=os.fspath(take))
        job_parts.append({"take": str(Path(take).resolve()),
                          "frames_dir": str(Path(folder).resolve()),
                          "frame_range": [int(first), int(last)]})  # fmt: skip
    job = {"parts": job_parts, "engine": engine, "samples": render_samples(engine, samples),
           "size": [int(size[0]), int(size[1])], "direct": direct, "gaze": gaze,
           "assets": assets}  # fmt: skip
    return run_job(job)


def calibrate(
    output: str | os.PathLike,
    mapping: str | None = None,
    *,
    channels: tuple[str, ...] | None = None,
    size: tuple[int, int] = (320, 240),
    engine: str = "workbench",
    fps: float = 10.0,
    samples: int | None = None,
    assets: str | None = None,
    progress: Callable[[str, int, int | None], None] | None = None,
):
    """Which ARKit channels a face tracker can see on the character: the calibration take
    (:func:`facecast.demo.performance.calibration`, each channel alone), rendered directly on the
    shapes — or, with ``mapping``, through that mapping and the face board — into the folder
    ``output`` (made if absent: ``calibration.fctake``, ``calibration.mp4``,
    ``calibration.json``), re-tracked with MediaPipe and read per channel
    (:func:`facecast.evaluation.retrack.visibility`). ``samples`` as for :func:`render_take`;
    ``progress(stage, done, total)`` for the render and the re-tracking. Returns the
    :class:`~facecast.evaluation.retrack.Visibility`.

    Raises
    ------
    FacecastError
        An unknown channel, mapping or engine (before anything is written), ``output``'s parent
        folder missing, no Blender or tracker.
    """
    import json

    from facecast.anim.ops import baked
    from facecast.demo.performance import calibration
    from facecast.evaluation.retrack import visibility
    from facecast.retarget import DEFAULT_MAPPING
    from facecast.sources.mediapipe import read_video
    from facecast.takes import Take
    from facecast.textfiles import write_atomic

    _check_engine(engine)
    batch, pulses = calibration(fps, channels=channels)
    meta = {"calibration": [[p.channel, p.start, p.end] for p in pulses]}
    take = baked(Take.from_frames(batch, meta=meta), fps, mapping or DEFAULT_MAPPING)
    out = Path(output)
    if not out.parent.is_dir():
        raise FacecastError("the output folder's parent does not exist", file=str(out))
    out.mkdir(exist_ok=True)
    path = take.save(out / "calibration.fctake")
    video = out / "calibration.mp4"

    def stage(name: str):
        return None if progress is None else lambda done, total: progress(name, done, total)

    render_take(path, video, engine=engine, size=size, assets=assets, direct=mapping is None,
                progress=stage("rendering"), samples=samples)  # fmt: skip
    observed = read_video(str(video), progress=stage("re-tracking"))
    result = visibility(observed, take.frames)
    result.video, result.mapping = str(video), mapping
    write_atomic(out / "calibration.json", json.dumps(result.as_dict(), indent=1) + "\n")
    return result


#: what a failed ``facecast`` command puts before its one line on stderr (facecast.cli.main)
_CLI_ERROR = "facecast: error: "


def judge_render(
    video: str | os.PathLike,
    take: str | os.PathLike,
    *,
    python: str | os.PathLike | None = None,
    calibration: str | os.PathLike | None = None,
    progress: Callable[[int, int | None], None] | None = None,
    stop: threading.Event | None = None,
) -> dict:
    """The judge on a rendered ``video`` of ``take`` (:func:`facecast.pipeline.retrack`): in this
    Python, or — with ``python``, another Python that has facecast and MediaPipe
    (``facecast[mediapipe]``; Blender's own seldom has) — as ``python -m facecast eval retrack
    --json`` there. Returns the report as that command prints it (``RetrackReport.as_dict``).
    ``progress(done, total)`` after each frame tracked; ``stop``, set from another thread, ends
    the judging early (the other Python's process is killed).

    Raises
    ------
    FacecastError
        The judge's own error (a missing video or take, no face tracker, ...) as its one line;
        ``python`` missing, not runnable or without facecast; "judging stopped" after ``stop``.
    """
    stopped = FacecastError("judging stopped")
    if python is None:
        from facecast.pipeline import retrack

        def tracked(done: int, total: int | None = None) -> None:
            if stop is not None and stop.is_set():
                raise stopped
            if progress is not None:
                progress(done, total)

        return retrack(video, take, calibration=calibration, progress=tracked).as_dict()
    import json
    import subprocess

    from facecast.blenderjob import read_progress

    exe = Path(python)
    if not exe.is_file():
        raise FacecastError("no such Python for the judge", file=str(exe))
    cmd = [str(exe), "-m", "facecast", "eval", "retrack", os.fspath(video), "--reference",
           os.fspath(take), "--json", "--quiet", "--progress-lines"]  # fmt: skip
    if calibration is not None:
        cmd += ["--calibration", os.fspath(calibration)]
    # not Blender's own Python settings: the other Python finds its own packages
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH")}
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=env)  # fmt: skip
    except OSError as e:
        raise FacecastError(f"cannot run the judge's Python: {e.strerror or e}",
                            file=str(exe)) from None  # fmt: skip
    out: list[str] = []
    said: list[str] = []
    helpers = [threading.Thread(target=lambda: out.extend(proc.stdout), daemon=True)]

    def watch(stop: threading.Event) -> None:  # kills the judge when asked to stop
        while proc.poll() is None:
            if stop.wait(0.1):
                proc.kill()
                return

    if stop is not None:
        helpers.append(threading.Thread(target=watch, args=(stop,), daemon=True))
    with proc:
        for t in helpers:
            t.start()
        for line in proc.stderr:
            tracked = read_progress(line)
            if tracked is None:
                said.append(line)
            elif progress is not None:
                progress(*tracked)
        proc.wait()
        for t in helpers:
            t.join()
    if stop is not None and stop.is_set():
        raise stopped
    stdout = "".join(out)
    if proc.returncode != 0:
        lines = [ln.strip() for ln in said if ln.strip()]
        last = lines[-1] if lines else f"exited with code {proc.returncode}"
        if last.startswith(_CLI_ERROR):
            raise FacecastError(last.removeprefix(_CLI_ERROR))
        raise FacecastError(f"the judge's Python failed: {last}", file=str(exe))
    try:
        return json.loads(stdout)
    except json.JSONDecodeError:
        raise FacecastError("the judge's Python printed no report", file=str(exe)) from None
