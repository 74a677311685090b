"""Batch benchmarks (issue 17): ``facecast batch`` on Dask distributed against the same steps in
one process.

- throughput: 8 takes of 60 s (the six-emotion performance stretched to a minute, 60 fps,
  tracker noise) through import, bake (the retargeting onto the rig) and simplify: in one
  process, calling each step's task function one after the other (the baseline), and on a local
  Dask cluster of 1 and 2 worker processes (started before the clock, as a running cluster
  would be); takes per second, each side timed once from a clean output folder;
- scheduler overhead: 500 tasks that do nothing, submitted and gathered on one worker, against
  calling the function 500 times here; the difference per task;
- render split: one take of 20 s (600 frames, 320×240, FXAA) rendered with ``chunk = 150``
  on 1 worker and on 2, both joined into one MP4.

Before any figure is kept, the two sides are checked to agree: the batch's baked and simplified
takes hold the same curves as the in-process run's (to 1e-6 rig units: Dask's workers run BLAS
on one thread, which sums float32 weights in another order), and the two renders decode to the same
frames. Usage: ``python benchmarks/batch.py [--write-readme]`` (the render part needs the bpy
wheel: ``make blender-env``).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from facecast.batch import _settings, read_manifest, run_batch, run_step
from facecast.demo.performance import six_emotions
from facecast.takes import Take, load_take

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_readme_block

STEPS = """
takes = ["takes/*.fctake"]
output = "{output}"
[bake]
[simplify]
max_error = 0.005
"""


def minute_takes(folder: Path, n: int) -> None:
    folder.mkdir(parents=True)
    for i in range(n):
        rng = np.random.default_rng(i)
        frames, _ = six_emotions(onset=1.5, apex=4.0, offset=1.5, gap=3.0, noise=0.01, rng=rng)
        Take.from_frames(frames).save(folder / f"take{i}.fctake")


def in_process(manifest: Path) -> float:
    """The steps' own task functions, one take after the other, here."""
    job = read_manifest(manifest)
    m = job.manifest
    t = time.perf_counter()
    for name, src in job.takes.items():
        d = job.output / name
        d.mkdir(parents=True)
        run_step("import", name, [str(src)], str(d / "take.fctake"), {})
        run_step("bake", name, [str(d / "take.fctake")], str(d / "baked.fctake"),
                 _settings(m.bake))  # fmt: skip
        run_step("simplify", name, [str(d / "baked.fctake")], str(d / "simplified.fctake"),
                 _settings(m.simplify))  # fmt: skip
    return time.perf_counter() - t


def same_curves(a: Path, b: Path) -> None:
    for name in ("baked.fctake", "simplified.fctake"):
        for take in sorted(p.name for p in a.iterdir()):
            x, y = load_take(a / take / name).curves, load_take(b / take / name).curves
            assert x.channels == y.channels and np.array_equal(x.x, y.x)
            # the workers run NumPy's BLAS on one thread (Dask sets it), this process on all:
            # float32 sums in another order differ in the last bit (seen: 3e-8 rig units)
            diff = float(np.abs(x.y - y.y).max())
            assert diff <= 1e-6, (take, name, diff)


def on_cluster(manifest: Path, workers: int) -> tuple[float, dict]:
    from distributed import LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster:  # fmt: skip
        t = time.perf_counter()
        report = run_batch(manifest, scheduler=cluster.scheduler_address)
        return time.perf_counter() - t, report.as_dict()


def _nothing(i: int) -> int:
    return i


def overhead(n: int = 500) -> tuple[float, float]:
    from distributed import Client, LocalCluster

    t = time.perf_counter()
    for i in range(n):
        _nothing(i)
    here = time.perf_counter() - t
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
        client.submit(_nothing, -1).result()  # the worker is warm
        t = time.perf_counter()
        futures = [client.submit(_nothing, i, pure=False) for i in range(n)]
        assert client.gather(futures) == list(range(n))
        there = time.perf_counter() - t
    return here / n, there / n


def render_split(tmp: Path) -> tuple[float, float, int]:
    folder = tmp / "long" / "takes"
    folder.mkdir(parents=True)
    rng = np.random.default_rng(20)
    frames, _segments = six_emotions(onset=0.8, apex=1.0, offset=0.8, gap=0.7, noise=0.01,
                                     rng=rng)  # fmt: skip
    Take.from_frames(frames).save(folder / "long.fctake")
    times, videos = {}, {}
    for workers in (1, 2):
        manifest = tmp / "long" / f"render{workers}.toml"
        manifest.write_text(f'takes = ["takes/*.fctake"]\noutput = "out{workers}"\n[bake]\n'
                            '[render]\nsize = [320, 240]\nsamples = 1\nchunk = 150\n')  # fmt: skip
        times[workers], report = on_cluster(manifest, workers)
        assert report["failed"] == 0, report
        videos[workers] = tmp / "long" / f"out{workers}" / "long" / "render.mp4"
    a, b = _decoded(videos[1]), _decoded(videos[2])
    assert a.shape == b.shape and np.array_equal(a, b), "the two renders differ"
    return times[1], times[2], len(a)


def _decoded(path: Path) -> np.ndarray:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    w, h = next(gen)["size"]
    return np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--takes", type=int, default=8)
    ap.add_argument("--no-render", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="facecast-bench-batch-"))
    try:
        minute_takes(tmp / "takes", args.takes)
        runs = {}
        for label in ("here", "w1", "w2"):
            (tmp / f"{label}.toml").write_text(STEPS.format(output=f"out-{label}"))
        runs["here"] = in_process(tmp / "here.toml")
        runs["w1"], r1 = on_cluster(tmp / "w1.toml", 1)
        runs["w2"], r2 = on_cluster(tmp / "w2.toml", 2)
        for r in (r1, r2):
            assert r["done"] == args.takes and r["failed"] == 0, r
        same_curves(tmp / "out-here", tmp / "out-w1")
        same_curves(tmp / "out-here", tmp / "out-w2")
        per_here, per_task = overhead()
        n = args.takes
        lines = [
            f"| {n} takes of 60 s: import + bake + simplify | takes/s | × one process |",
            "|---|---|---|",
            f"| one process (the baseline) | {n / runs['here']:.2f} | 1.00× |",
            f"| Dask, 1 worker | {n / runs['w1']:.2f} | {runs['here'] / runs['w1']:.2f}× |",
            f"| Dask, 2 workers | {n / runs['w2']:.2f} | {runs['here'] / runs['w2']:.2f}× |",
            "",
            f"Scheduler overhead: {per_task * 1e3:.2f} ms per task (500 empty tasks on one "
            f"worker; the same calls here: {per_here * 1e6:.2f} µs each).",
        ]
        if not args.no_render:
            one, two, frames = render_split(tmp)
            lines += [
                "",
                f"Render of one take split into frame ranges of 150 ({frames} frames, 320×240, "
                f"FXAA, joined into one MP4): 1 worker {one:.1f} s, 2 workers {two:.1f} s "
                f"({one / two:.2f}× faster; the two videos decode to the same frames).",
            ]
        print("\n".join(lines))
        if args.write_readme:
            write_readme_block("batch", lines)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
