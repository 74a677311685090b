"""``facecast batch MANIFEST``: many takes through the same steps, on Dask distributed.

A manifest (TOML) names the takes (paths or globs, relative to the manifest) and the steps, each
a table of its settings::

    takes = ["takes/*.fctake", "phone/*.csv"]
    output = "out"                       # a folder per take inside it (default "batch")

    [bake]                               # mapping, fps, rig
    mapping = "paper-fit"
    [simplify]                           # max_error (rig units), align
    max_error = 0.005
    [export]                             # formats: glb, csv, bvh, json
    formats = ["glb", "csv"]
    [render]                             # engine, size, samples, direct, gaze, chunk
    size = [320, 240]
    chunk = 300                          # frames per task: a long take renders on many workers
    [retrack]                            # the judge, on the render; calibration (optional):
    calibration = "calibration.json"     # an eval calibrate result, for mean r without the
                                         # channels it found unseen

Every take is imported (``take.fctake``), then each step given runs on what the step before it
wrote: ``baked.fctake``, ``simplified.fctake``, ``export.<format>``, ``render.mp4`` (frame ranges
of ``chunk`` frames rendered as PNG on any worker, joined in order), ``retrack.json``.

Each output is written atomically (under a temporary name, renamed when complete) and then a
record beside it, ``<output>.record.json``: the step, the SHA-256 of each input file, the
settings, facecast's version, and the output's own SHA-256. A step whose record matches its
inputs and settings, and whose output still has the recorded hash, is skipped, so a rerun does
only what changed. A worker that dies mid-task leaves at most a temporary file (swept by the
next attempt); Dask reruns the task on another worker. A take that fails is reported with its
step and one line, and the other takes go on.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import time
import tomllib
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field

from facecast.errors import FacecastError
from facecast.models import Finite, Flag, FrozenModel, Name, validate

__all__ = ["STEPS", "BatchError", "BatchReport", "Manifest", "read_manifest", "run_batch"]

#: the steps, in the order they run for a take
STEPS = ("import", "bake", "simplify", "export", "render", "retrack")
EXPORT_FORMATS = ("glb", "csv", "bvh", "json")


class BatchError(FacecastError):
    """A manifest that cannot run (bad TOML, an unknown step or setting, a glob matching
    nothing, two takes of one name) or a cluster that cannot be reached."""


class BakeSettings(FrozenModel):
    mapping: Name = "paper-fit"
    fps: Annotated[Finite, Field(gt=0, le=1000)] = 30.0
    rig: Name | None = None


class SimplifySettings(FrozenModel):
    max_error: Annotated[Finite, Field(gt=0)] = 0.005
    align: Flag = False


class ExportSettings(FrozenModel):
    formats: Annotated[tuple[Literal[EXPORT_FORMATS], ...], Field(min_length=1)] = ("glb",)


class RenderSettings(FrozenModel):
    engine: Literal["workbench", "eevee", "cycles"] = "workbench"
    size: tuple[Annotated[int, Field(ge=16, le=8192)], Annotated[int, Field(ge=16, le=8192)]] = (
        320,
        240,
    )
    samples: Annotated[int, Field(ge=0, le=4096)] | None = None
    direct: Flag = False
    gaze: Literal["rotation", "target"] = "rotation"
    #: frames per render task: a longer take is split into ranges of this many frames, rendered
    #: by several workers and joined; shorter takes are rendered together up to this many
    #: (one Blender start and one character build per task)
    chunk: Annotated[int, Field(ge=1, le=100_000)] = 300


class RetrackSettings(FrozenModel):
    #: an ``eval calibrate`` result (its calibration.json or folder), relative to the manifest
    calibration: Name | None = None


class Manifest(FrozenModel):
    takes: Annotated[tuple[Name, ...], Field(min_length=1)]
    output: Name = "batch"
    bake: BakeSettings | None = None
    simplify: SimplifySettings | None = None
    export: ExportSettings | None = None
    render: RenderSettings | None = None
    retrack: RetrackSettings | None = None


@dataclass(frozen=True)
class Job:
    """A manifest read: its settings, where outputs go, and the takes by name."""

    manifest: Manifest
    path: Path
    output: Path
    takes: dict[str, Path]
    #: the retrack step's calibration file, resolved (None without one)
    calibration: Path | None = None


def read_manifest(path: str | os.PathLike) -> Job:
    """Read and check a manifest: one line naming the file and the field when it is wrong."""
    shown = os.fspath(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BatchError("no such manifest", file=shown) from None
    except (OSError, UnicodeDecodeError) as e:
        raise BatchError(f"cannot read the manifest: {e}", file=shown) from None
    except tomllib.TOMLDecodeError as e:
        raise BatchError(f"not TOML: {e}", file=shown) from None
    m = validate(Manifest, data, shown, BatchError)
    needs = {"simplify": "bake", "export": "bake", "render": "bake", "retrack": "render"}
    for step, before in needs.items():
        if getattr(m, step) is not None and getattr(m, before) is None:
            raise BatchError(f"the {step} step needs a [{before}] step", file=shown, column=step)
    base = Path(path).resolve().parent
    takes: dict[str, Path] = {}
    for i, pattern in enumerate(m.takes):
        found = sorted(p for p in base.glob(pattern) if p.is_file()) if _is_glob(pattern) else []
        if not _is_glob(pattern):
            p = base / pattern
            if not p.is_file():
                raise BatchError(f"no such take {pattern!r}", file=shown, column=f"takes[{i}]")
            found = [p]
        if not found:
            raise BatchError(f"{pattern!r} matches no file", file=shown, column=f"takes[{i}]")
        for p in found:
            name = _take_name(p)
            if name in takes and takes[name] != p.resolve():
                raise BatchError(f"two takes are named {name!r}: {takes[name]} and {p}",
                                 file=shown, column=f"takes[{i}]")  # fmt: skip
            takes[name] = p.resolve()
    calibration = None
    if m.retrack is not None and m.retrack.calibration is not None:
        from facecast.evaluation.retrack import calibration_file, read_calibration

        calibration = calibration_file(base / m.retrack.calibration).resolve()
        if not calibration.is_file():
            raise BatchError(f"no such calibration {m.retrack.calibration!r}", file=shown,
                             column="retrack.calibration")  # fmt: skip
        try:  # a calibration that cannot be read fails here, before anything runs
            read_calibration(calibration)
        except FacecastError as e:
            raise BatchError(str(e), file=shown, column="retrack.calibration") from None
    return Job(m, Path(path).resolve(), base / m.output, takes, calibration)


def _is_glob(pattern: str) -> bool:
    return any(c in pattern for c in "*?[")


def _take_name(path: Path) -> str:
    """The take's folder name under the output: the file's name without its ending."""
    return path.stem


# -- the tasks (run on the workers; every argument and result is plain data)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _record_path(output: Path) -> Path:
    return output.with_name(output.name + ".record.json")


def _key(step: str, inputs: dict[str, str], settings: dict) -> str:
    from facecast import __version__

    text = json.dumps([step, inputs, settings, __version__], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _current(output: Path, key: str) -> dict | None:
    """The output's record when it is up to date (same key, the output's hash unchanged)."""
    try:
        rec = json.loads(_record_path(output).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("key") != key or not output.exists():
        return None
    if rec.get("sha256") != _sha256(output):
        return None
    return rec


def _sweep(output: Path) -> None:
    """Remove what a killed attempt left beside ``output`` (its temporary files)."""
    for stale in output.parent.glob(f".{output.name}.*"):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)


def _commit(step: str, name: str, output: Path, key: str, inputs: dict, settings: dict,
            started: float, info: dict) -> dict:  # fmt: skip
    from facecast.textfiles import write_atomic

    rec = {"step": step, "take": name, "output": output.name, "key": key, "inputs": inputs,
           "settings": settings, "sha256": _sha256(output), "bytes": output.stat().st_size,
           "seconds": round(time.perf_counter() - started, 3), **info}  # fmt: skip
    write_atomic(_record_path(output), json.dumps(rec, indent=1))
    return {**rec, "status": "done"}


def _import(inputs: list[Path], output: Path, settings: dict) -> dict:
    from facecast.formats import import_take
    from facecast.textfiles import write_atomic

    take = import_take(inputs[0])
    write_atomic(output, take.to_bytes())
    return {"frames": len(take)}


def _load(path: Path):
    from facecast.takes import load_take

    return load_take(path)


def _bake(inputs: list[Path], output: Path, settings: dict) -> dict:
    from facecast.anim.ops import baked
    from facecast.textfiles import write_atomic

    take = baked(_load(inputs[0]), settings["fps"], settings["mapping"], settings["rig"])
    write_atomic(output, take.to_bytes())
    return {"keys": take.curves.keys, "channels": len(take.curves.channels)}


def _simplify(inputs: list[Path], output: Path, settings: dict) -> dict:
    from facecast.anim.ops import simplified
    from facecast.textfiles import write_atomic

    res = simplified(_load(inputs[0]), settings["max_error"], settings["align"])
    write_atomic(output, res.take.to_bytes())
    return {"keys_before": res.keys_before, "keys_after": res.keys_after,
            "max_error": res.max_error}  # fmt: skip


def _export(inputs: list[Path], output: Path, settings: dict) -> dict:
    from facecast.formats import export_take

    export_take(_load(inputs[0]), output)  # written atomically by the format's writer
    return {"format": settings["format"]}


def _retrack(inputs: list[Path], output: Path, settings: dict) -> dict:
    from facecast.pipeline import retrack
    from facecast.textfiles import write_atomic

    report = retrack(inputs[0], inputs[1], calibration=inputs[2] if len(inputs) > 2 else None)
    d = report.as_dict()
    write_atomic(output, json.dumps(d, indent=1))
    return {"frames": d["frames"], "detected": d["detected"], "mean_r": d["mean_r"],
            "mean_r_seen": d["mean_r_seen"]}  # fmt: skip


_STEPS: dict[str, Callable[[list[Path], Path, dict], dict]] = {
    "import": _import,
    "bake": _bake,
    "simplify": _simplify,
    "export": _export,
    "retrack": _retrack,
}


def run_step(step: str, name: str, inputs: list[str], output: str, settings: dict,
             *_after: Any) -> dict:  # fmt: skip
    """One step of one take: skipped when its record is current, else run and recorded.
    ``_after``: the results of the steps it waits for (Dask passes them; unused)."""
    started = time.perf_counter()
    paths = [Path(p) for p in inputs]
    out = Path(output)
    hashes = {p.name: _sha256(p) for p in paths}
    key = _key(step, hashes, settings)
    rec = _current(out, key)
    if rec is not None:
        return {**rec, "status": "skipped"}
    _sweep(out)
    info = _STEPS[step](paths, out, settings)
    return _commit(step, name, out, key, hashes, settings, started, info)


def _render_settings(settings: dict) -> dict:
    """What the rendered video depends on (not how it is split into tasks)."""
    return {k: v for k, v in settings.items() if k != "chunk"}


def render_plan(name: str, take: str, output: str, settings: dict, *_after: Any) -> dict:
    """Whether the take's render is current, and if not its frame count (frames 0..last of the
    scene, as the Blender job puts the take: up to the last key)."""
    out, path = Path(output), Path(take)
    inputs = {path.name: _sha256(path)}
    key = _key("render", inputs, _render_settings(settings))
    rec = _current(out, key)
    if rec is not None:
        return {**rec, "status": "skipped"}
    cs = _load(path).curves
    if cs is None:
        raise FacecastError("the take has no curves: bake it first", file=take)
    last = int(cs.x.max()) if cs.keys else 1  # the Blender job's last frame (scene.frame_end)
    return {"status": "todo", "frames": last + 1, "fps": cs.fps, "key": key, "inputs": inputs}


def render_group(parts: list[dict], settings: dict) -> list[dict]:
    """Frame ranges (``take``, ``folder``, ``first``, ``last``), of one take or several, each
    as a PNG sequence in its folder, in one Blender run (the character built once). When the
    run fails, each part is tried alone, so that one bad take fails only itself."""
    from facecast.app import render_parts

    s = _render_settings(settings)

    def run(group: list[dict]) -> None:
        render_parts([(p["take"], p["folder"], (p["first"], p["last"])) for p in group],
                     s["engine"], tuple(s["size"]), s["samples"], s["direct"],
                     s["gaze"])  # fmt: skip

    try:
        run(parts)
        return [{**p, "ok": True} for p in parts]
    except FacecastError as e:
        if len(parts) == 1:
            raise
        first_error = e
    out = []
    for p in parts:
        try:
            run([p])
            out.append({**p, "ok": True})
        except FacecastError as e:
            out.append({**p, "ok": False, "error": str(e)})
    if all(not p["ok"] for p in out):
        raise first_error
    return out


def render_join(name: str, take: str, output: str, settings: dict, plan: dict,
                folders: list[str], *groups: list[dict]) -> dict:  # fmt: skip
    """The take's parts (``folders``, found in the render groups' results), in order, encoded
    as one MP4 at the take's rate (``plan``: what :func:`render_plan` found); then the parts
    go."""
    from facecast.textfiles import replacing
    from facecast.video import encode_frames

    started = time.perf_counter()
    out = Path(output)
    mine = {p["folder"]: p for g in groups for p in g if p["folder"] in folders}
    pngs: list[Path] = []
    for folder in folders:
        part = mine.get(folder)
        if part is None or not part["ok"]:
            why = part.get("error") if part else "not rendered"
            raise FacecastError(f"frames of the render failed: {why}", file=take)
        files = sorted(Path(folder).glob("frame_*.png"))
        if len(files) != part["last"] - part["first"] + 1:
            raise FacecastError(f"frames {part['first']}-{part['last']}: {len(files)} rendered",
                                file=folder)  # fmt: skip
        pngs += files
    _sweep(out)
    with replacing(out) as tmp:
        encode_frames(pngs, plan["fps"], tmp)
    rec = _commit("render", name, out, plan["key"], plan["inputs"], _render_settings(settings),
                  started, {"frames": len(pngs), "parts": len(folders)})  # fmt: skip
    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)
    return rec


# -- the driver


@dataclass
class TakeResult:
    name: str
    source: str
    steps: dict[str, str] = field(default_factory=dict)  # step -> done | skipped | failed
    error: str | None = None
    failed_step: str | None = None
    seconds: float = 0.0

    @property
    def status(self) -> str:
        if self.error:
            return "failed"
        return "done" if "done" in self.steps.values() else "skipped"

    def as_dict(self) -> dict:
        return {"take": self.name, "source": self.source, "status": self.status,
                "steps": self.steps, "failed_step": self.failed_step, "error": self.error,
                "seconds": round(self.seconds, 3)}  # fmt: skip


@dataclass
class BatchReport:
    manifest: str
    output: str
    scheduler: str
    workers: int
    takes: list[TakeResult]
    tasks: int
    seconds: float

    def count(self, status: str) -> int:
        return sum(t.status == status for t in self.takes)

    def as_dict(self) -> dict:
        return {"manifest": self.manifest, "output": self.output, "scheduler": self.scheduler,
                "workers": self.workers, "tasks": self.tasks, "seconds": round(self.seconds, 3),
                "done": self.count("done"), "skipped": self.count("skipped"),
                "failed": self.count("failed"),
                "takes": [t.as_dict() for t in self.takes]}  # fmt: skip


def _settings(model: FrozenModel | None) -> dict:
    return {} if model is None else json.loads(model.model_dump_json())


def _client(scheduler: str | None, workers: int | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise BatchError("facecast batch needs Dask (pip install 'facecast[batch]')") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError, ValueError) as e:
            raise BatchError(f"cannot reach the scheduler {scheduler}: {e}") from None
    n = workers or min(2, os.cpu_count() or 1)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.CRITICAL)  # fmt: skip
    return Client(cluster), cluster


def run_batch(
    manifest: str | os.PathLike,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> BatchReport:
    """Run a manifest's takes through its steps on a Dask cluster: ``scheduler`` (an address
    such as ``tcp://10.0.0.5:8786``), else a local cluster of ``workers`` processes (default 2)
    on loopback. ``progress(done, total)`` after each task."""
    job = read_manifest(manifest)
    m = job.manifest
    started = time.perf_counter()
    try:
        job.output.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BatchError(f"cannot make the output folder: {e}", file=str(job.output)) from None
    client, cluster = _client(scheduler, workers)
    try:
        return _drive(client, job, m, started, scheduler, progress)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _drive(client, job: Job, m: Manifest, started: float, scheduler, progress) -> BatchReport:
    from distributed import as_completed

    run = uuid.uuid4().hex[:8]
    results = {name: TakeResult(name, str(src)) for name, src in job.takes.items()}
    # future key -> (take, step, kind): kind "step" (a step's result), "plan" (is the render
    # current?), "part" (a frame range rendered), "join" (the render's result)
    tags: dict[str, tuple[str, str, str]] = {}
    pending = as_completed()
    total = 0

    def submit(kind, name, step, fn, *args):
        nonlocal total
        f = client.submit(fn, *args, key=f"{step}-{kind}-{name}-{run}-{uuid.uuid4().hex[:6]}",
                          pure=False)  # fmt: skip
        tags[f.key] = (name, step, kind)
        pending.add(f)
        total += 1
        return f

    render_input: dict[str, Path] = {}
    plans: dict[str, dict] = {}  # take -> its render's key, frame-range folders, groups
    queue: list[dict] = []  # frame ranges not yet in a render task
    plans_left = len(job.takes) if m.render is not None else 0

    def flush(force: bool) -> None:
        """Put the queued frame ranges into render tasks of about ``chunk`` frames each (a
        long take's ranges one by one, short takes together), then join every take whose
        ranges are all in tasks."""
        chunk = m.render.chunk
        while queue and (force or sum(p["last"] - p["first"] + 1 for p in queue) >= chunk):
            group, frames = [], 0
            while queue and (not group or frames + queue[0]["last"] - queue[0]["first"] + 1
                             <= chunk):  # fmt: skip
                part = queue.pop(0)
                group.append(part)
                frames += part["last"] - part["first"] + 1
            names = list(dict.fromkeys(p["name"] for p in group))
            g = submit("group", names[0], "render", render_group, group, _settings(m.render))
            for n in names:
                plans[n]["groups"].append(g)
        waiting = {p["name"] for p in queue}
        for n, plan in list(plans.items()):
            if n not in waiting and plan["groups"]:
                d = job.output / n
                submit("join", n, "render", render_join, n, str(render_input[n]),
                       str(d / "render.mp4"), _settings(m.render), plan["found"], plan["folders"],
                       *plan["groups"])  # fmt: skip
                del plans[n]

    for name, src in job.takes.items():
        d = job.output / name
        d.mkdir(exist_ok=True)
        last = submit("step", name, "import", run_step, "import", name, [str(src)],
                      str(d / "take.fctake"), {})  # fmt: skip
        last_path = d / "take.fctake"
        for step, file in (("bake", "baked.fctake"), ("simplify", "simplified.fctake")):
            settings = getattr(m, step)
            if settings is not None:
                last = submit("step", name, step, run_step, step, name, [str(last_path)],
                              str(d / file), _settings(settings), last)  # fmt: skip
                last_path = d / file
        if m.export is not None:
            for fmt in m.export.formats:
                submit("step", name, "export", run_step, "export", name, [str(last_path)],
                       str(d / f"export.{fmt}"), {"format": fmt}, last)  # fmt: skip
        if m.render is not None:
            render_input[name] = last_path
            submit("plan", name, "render", render_plan, name, str(last_path),
                   str(d / "render.mp4"), _settings(m.render), last)  # fmt: skip

    done = 0
    for f in pending:
        name, step, kind = tags[f.key]
        res = results[name]
        done += 1
        if progress is not None:
            progress(done, total)
        if f.status != "finished":
            if res.failed_step is None or STEPS.index(step) < STEPS.index(res.failed_step):
                res.error, res.failed_step = _why(f), step
            res.steps[step] = "failed"
            if kind == "plan":
                plans_left -= 1
                flush(force=plans_left == 0)
            continue
        out = f.result()
        if kind == "group":
            continue  # each take's join reports its render
        res.seconds += float(out.get("seconds", 0.0))
        d = job.output / name
        if kind == "plan":
            plans_left -= 1
            if out["status"] != "todo":
                flush(force=plans_left == 0)
            else:
                n, chunk = out["frames"], m.render.chunk
                ranges = [(a, min(a + chunk, n) - 1) for a in range(0, n, chunk)]
                plan = plans[name] = {"found": out, "groups": [], "folders": []}
                for first, last in ranges:
                    folder = str(d / f".render-part-{first:06d}-{last:06d}")
                    plan["folders"].append(folder)
                    queue.append({"name": name, "take": str(render_input[name]),
                                  "folder": folder, "first": first, "last": last})  # fmt: skip
                flush(force=plans_left == 0)
                continue
        previous = res.steps.get(step)
        res.steps[step] = "done" if "done" in (previous, out["status"]) else out["status"]
        if step == "render" and m.retrack is not None:
            inputs = [str(d / "render.mp4"), str(render_input[name])]
            if job.calibration is not None:  # an input: a new calibration judges again
                inputs.append(str(job.calibration))
            submit("step", name, "retrack", run_step, "retrack", name, inputs,
                   str(d / "retrack.json"), {})  # fmt: skip
    workers = len(client.scheduler_info().get("workers", {}))
    return BatchReport(str(job.path), str(job.output), scheduler or "local", workers,
                       list(results.values()), total, time.perf_counter() - started)  # fmt: skip


def _why(f) -> str:
    try:
        return _one_line(f.exception())
    except Exception as e:  # a cancelled task (its scheduler went away) has no exception
        return f"{f.status}: {type(e).__name__}"


def _one_line(e: BaseException | None) -> str:
    if isinstance(e, FacecastError):
        return str(e)
    text = f"{type(e).__name__}: {e}".strip()
    return text.splitlines()[0] if text else "failed"
