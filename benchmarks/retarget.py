"""Benchmark of the retargeter against a plain-Python implementation of the paper's add-on loop.

Measures, in one run on one core (BLAS limited to one thread):

- batch: frames per second of ``Retargeter.process`` on 1,000,000 frames of 51 FaceShift channels;
- live: per-frame latency of the same path on one-frame batches (F = 1), and of building the
  FrameBatch plus retargeting it (what a receiver does per packet);
- baseline: the paper add-on's algorithm in plain Python, per frame, nested loops over channels and
  controllers (mhx-face-panel.md §9), on a sample of the same frames.

Targets (issue 2): batch ≥ 2,000,000 frames/s and ≥ 300× the baseline; live ≤ 20 µs per frame.
Usage: ``python benchmarks/retarget.py [--frames N] [--write-readme]``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from facecast.frames import FrameBatch
from facecast.retarget import Retargeter, load_mapping
from facecast.rig import load_rig

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best, write_readme_block


def addon_baseline(names, weights, tracked, head, eyes, mapping, controllers, free):
    """The add-on's per-frame algorithm in plain Python: nested loops, dict look-ups, math.log."""
    log_base = math.log(3.5)
    out = []
    last = None
    for f in range(len(weights)):
        if not tracked[f]:
            out.append(last)
            continue
        row = weights[f]
        offsets = {}
        for k in controllers:
            v = [0.0, 0.0, 0.0]
            for c, name in enumerate(names):
                entry = mapping.get(name)
                if entry is not None and k in entry:
                    w = min(max(row[c], 0.0), 1.0)
                    off = entry[k]
                    v[0] += w * off[0]
                    v[1] += w * off[1]
                    v[2] += w * off[2]
            for i in range(3):
                d = v[i]
                v[i] = math.copysign(math.log(1.0 + abs(d)) / log_base, d) if d else 0.0
            offsets[k] = v
        retraction = -1.8 * (offsets["PMouth_R"][2] + offsets["PMouth_L"][2]) / 2
        pose = []
        for k in controllers:
            for axis in free[k]:
                pose.append(min(max(offsets[k]["xyz".index(axis)], -0.25), 0.25))
        pose.append(min(max(retraction, 0.0), 1.0))
        jl = min(max(row[names.index("JawLeft")], 0.0), 1.0)
        jr = min(max(row[names.index("JawRight")], 0.0), 1.0)
        pose.append(5.0 * jl - 5.0 * jr)
        q = head[f]
        pose += [q[0], q[1], -q[2], -q[3]]
        pose += [eyes[f][0], -eyes[f][1], eyes[f][0], -eyes[f][1]]
        out.append(pose)
        last = pose
    return out


def make_frames(n: int, rng: np.random.Generator) -> FrameBatch:
    weights = rng.random((n, 51), dtype=np.float32)
    weights[weights < 0.5] = 0.0  # sparse, as real faces are
    head = rng.normal(size=(n, 4))
    head /= np.linalg.norm(head, axis=1, keepdims=True)
    return FrameBatch(
        time=np.arange(n) / 60.0,
        weights=weights,
        schema="faceshift51",
        tracked=rng.random(n) > 0.01,
        head_rotation=head,
        eyes=rng.uniform(-20, 20, (n, 4)),
    )


def main() -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--baseline-frames", type=int, default=3_000)
    parser.add_argument("--live-calls", type=int, default=20_000)
    parser.add_argument("--write-readme", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    batch = make_frames(args.frames, rng)
    mapping = load_mapping("paper")
    rig = load_rig("mhx-panel")
    table = {}
    for e in mapping.entries:
        table.setdefault(e.source, {})[e.control] = list(e.offset)
    controllers = [c.name for c in rig.controls]
    free = {c.name: list(c.axes) for c in rig.controls}

    with threadpool_limits(1):
        # Baseline on a sample, starting at a tracked frame.
        start = int(np.argmax(batch.tracked))
        sample = batch.select(slice(start, start + args.baseline_frames))
        py_args = (
            list(sample.channels),
            sample.weights.astype(np.float64).tolist(),
            sample.tracked.tolist(),
            sample.head_rotation.tolist(),
            sample.eyes.tolist(),
            table,
            controllers,
            free,
        )
        base_t = best(lambda: addon_baseline(*py_args), 3)  # timed as the vectorised side is
        base_fps = len(sample) / base_t
        ref = np.array(addon_baseline(*py_args), dtype=np.float64)
        got = Retargeter(mapping, rig).process(sample).values
        err = float(np.abs(got - ref).max())
        assert err < 1e-5, f"vectorised and baseline disagree by {err}"

        r = Retargeter(mapping, rig)
        r.process(batch.select(slice(0, 1000)))  # compile the plan
        batch_t = best(lambda: r.process(batch), 3)
        batch_fps = len(batch) / batch_t

        singles = [batch.select(slice(i, i + 1)) for i in range(start, start + 100)]
        live = Retargeter(mapping, rig)
        for s in singles:
            live.process(s)
        calls = args.live_calls

        def live_loop():
            for i in range(calls):
                live.process(singles[i % 100])

        live_us = best(live_loop, 3) / calls * 1e6
        raw = [(s.time, s.weights, s.tracked, s.head_rotation, s.eyes) for s in singles]

        def build_loop():
            for i in range(calls):
                t, w, k, h, e = raw[i % 100]
                live.process(
                    FrameBatch(
                        time=t, weights=w, schema="faceshift51", tracked=k, head_rotation=h, eyes=e
                    )
                )

        build_us = best(build_loop, 3) / calls * 1e6

    base_us = 1e6 / base_fps
    results = {
        "frames": len(batch),
        "batch_fps": batch_fps,
        "batch_ratio": batch_fps / base_fps,
        "live_us": live_us,
        "live_ratio": base_us / live_us,
        "live_with_batch_us": build_us,
        "baseline_fps": base_fps,
        "baseline_us": base_us,
        "max_abs_diff": err,
    }
    lines = [
        f"| batch retarget, {len(batch):,} frames × 51 channels | {batch_fps:,.0f} frames/s "
        f"| {results['batch_ratio']:,.0f}× | ≥ 2,000,000 frames/s, ≥ 300× |",
        f"| live retarget, one frame per call | {live_us:.1f} µs/frame "
        f"| {results['live_ratio']:,.0f}× | ≤ 20 µs |",
        f"| live, building the FrameBatch + retarget | {build_us:.1f} µs/frame "
        f"| {base_us / build_us:,.0f}× | — |",
        f"| baseline: the add-on's loop in plain Python | {base_fps:,.0f} frames/s "
        f"({base_us:.0f} µs/frame) | 1× | — |",
    ]
    print("| measurement | result | vs baseline | target |")
    print("|---|---|---|---|")
    print("\n".join(lines))
    print(f"(outputs of the two implementations agree to {err:.1e})")
    if args.write_readme:
        block = ["| measurement | result | vs baseline | target |", "|---|---|---|---|", *lines]
        write_readme_block("retarget", block)
    return results


if __name__ == "__main__":
    main()
