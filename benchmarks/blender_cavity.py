"""Under the bpy wheel: Workbench's frame time at 640×480 with each kind of cavity shading, on
the character with a take, the kinds alternating in one process (rounds of six frames each; the
machine's load falls on every kind alike). Reads ``{"take", "rounds"}`` on stdin, prints one JSON
line: the median seconds per frame of each kind and the median per-round ratio to ``WORLD``.
Called by ``benchmarks/blender.py``."""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "blender"))
from facecast_blender import headless, render

KINDS = ("WORLD", "SCREEN", "OFF")  # SCREEN: with render.CAVITY's factors


def main() -> None:
    job = json.loads(sys.stdin.read())
    take = headless._baked(job["take"])
    scene, body, arm = headless._build(job, take)
    headless._put(job, scene, body, arm, take, job["take"])
    render.frame_face(scene)
    render.set_engine(scene, "workbench")
    render.set_samples(scene, "workbench", None)
    scene.render.resolution_x, scene.render.resolution_y = 640, 480
    shading = scene.display.shading  # frame_face set render.CAVITY's factors
    first = scene.frame_start + 30
    bpy.ops.render.render(write_still=False)  # start-up, not timed
    times = {k: [] for k in KINDS}
    for _ in range(int(job.get("rounds", 4))):
        for kind in KINDS:
            shading.show_cavity = kind != "OFF"
            if kind != "OFF":
                shading.cavity_type = kind
            t = time.perf_counter()
            for f in range(first, first + 6):
                scene.frame_set(f)
                bpy.ops.render.render(write_still=False)
            times[kind].append((time.perf_counter() - t) / 6)
    world = times["WORLD"]
    out = {
        kind: {
            "s_per_frame": round(statistics.median(v), 4),
            "ratio": round(statistics.median(a / b for a, b in zip(v, world, strict=True)), 3),
        }
        for kind, v in times.items()
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
