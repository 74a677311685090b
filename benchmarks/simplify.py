"""Simplify benchmark: facecast against Blender's own decimate and Ramer–Douglas–Peucker.

For each take and requested error, Blender's ``graph.decimate`` (ERROR mode) runs on the baked
channels through the bpy wheel (``.venv-blender``, ``tests/blender/blender_decimate.py``); its
result is evaluated at every frame to get Blender's *measured* max error per channel, and facecast
and RDP then run at exactly that error, so key counts compare at equal error. The speed target is
timed on 10 minutes at 60 fps of 45 channels.

Targets (issue 5): ≤ 0.7× Blender's key count; 10 min × 60 fps × 45 channels in ≤ 2 s.
Usage: ``python benchmarks/simplify.py [--write-readme]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from facecast.anim.bake import bake
from facecast.anim.simplify import rdp, simplify_samples
from facecast.demo.performance import six_emotions
from facecast.formats import read_frames
from facecast.takes import Take

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, write_readme_block

BLENDER = ROOT / ".venv-blender" / "bin" / "python"
SHARED = ROOT / "tests" / "data"  # real recordings kept in the repository
SHARED_TAKE = SHARED / "llf_take_alex_rom_3_excerpt60.csv"
SHARED_LLV = SHARED / "llv_dao.gesichter"


def moving(baked, n=29):
    vals = baked.values[:, :n].astype(np.float64)
    live = [i for i in range(n) if np.ptp(vals[:, i]) > 0]
    return baked.frames, vals[:, live], [baked.channels[i] for i in live]


def compare(name, frames, vals, names, error):
    row = {"take": name, "frames": len(frames), "channels": len(names), "error": error}
    if BLENDER.exists():
        payload = json.dumps({"frames": frames.tolist(), "values": vals.T.tolist(), "error": error})
        out = subprocess.run(
            [str(BLENDER), str(ROOT / "tests/blender/blender_decimate.py")],
            input=payload, capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        ref = json.loads(out.stdout.strip().splitlines()[-1])
        eps = {n: e for n, e in zip(names, ref["max_error"], strict=True)}
        row.update(blender_keys=sum(ref["keys"]), blender_s=ref["seconds"])
    else:
        eps = dict.fromkeys(names, error)
    t = time.perf_counter()
    res = simplify_samples(frames, vals, names, eps)
    row.update(facecast_keys=res.keys_after, facecast_s=time.perf_counter() - t)
    row["numpy_keys"] = simplify_samples(frames, vals, names, eps, engine="numpy").keys_after
    row["facecast_max_error_ok"] = all(res.max_error[n] <= eps[n] + 1e-9 for n in names)
    x = frames.astype(np.float64)
    t = time.perf_counter()
    row["rdp_keys"] = sum(len(rdp(x, vals[:, i], eps[n])) for i, n in enumerate(names))
    row["rdp_s"] = time.perf_counter() - t
    row["max_eps"] = max(eps.values())
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--long-minutes", type=float, default=10.0)
    args = ap.parse_args()
    t = time.perf_counter()  # the first call loads the compiled engine (numba's on-disk cache)
    simplify_samples(np.arange(8), np.zeros((8, 1)), ["warm-up"], 0.01)
    first_call_s = time.perf_counter() - t
    rows = []
    if SHARED_TAKE.exists():
        real = moving(bake(Take.from_frames(read_frames(SHARED_TAKE)), fps=30))
        for e in (0.001, 0.003):
            rows.append(compare("real Live Link Face take CSV (shared excerpt), 30 fps", *real, e))
    if SHARED_LLV.exists():
        real = moving(bake(Take.from_frames(read_frames(SHARED_LLV)), fps=30))
        for e in (0.001, 0.003, 0.01):
            rows.append(compare("real Live Link Face recording `llv_dao`, 30 fps", *real, e))
    batch, _ = six_emotions(noise=0.002, rng=np.random.default_rng(0))
    demo = moving(bake(Take.from_frames(batch), fps=30))
    for e in (0.001, 0.003, 0.01):
        rows.append(compare("demo performance with tracker noise, 30 fps", *demo, e))
    clean, _ = six_emotions()
    demo = moving(bake(Take.from_frames(clean), fps=30))
    for e in (0.001, 0.003):
        rows.append(compare("demo performance, noise-free (synthetic smoothstep)", *demo, e))
    # speed: 10 minutes at 60 fps, 45 channels
    n = int(args.long_minutes * 60 * 60)
    b = bake(Take.from_frames(batch), fps=60)
    # 45 channels in rig units: the 29 control axes and mouth_retraction, then 15 of them again
    # (bone channels are in degrees or quaternions and need bounds of their own)
    cols = np.resize(np.arange(30), 45)
    tile = np.tile(b.values[:, cols], (int(np.ceil(n / len(b.frames))) + 1, 1))[:n]
    tile = tile.astype(np.float64) + np.random.default_rng(1).normal(0, 0.0005, tile.shape)
    names45 = [f"c{i}" for i in range(45)]
    t = time.perf_counter()
    res = simplify_samples(np.arange(n), tile, names45, 0.002)
    long_s = time.perf_counter() - t
    t = time.perf_counter()
    plain = simplify_samples(np.arange(n), tile, names45, 0.002, engine="numpy")
    plain_s = time.perf_counter() - t
    lines = [
        "| take | error bound | facecast keys (NumPy engine) | Blender decimate keys | RDP keys "
        "| facecast / Blender | time facecast / Blender |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = f"{r['facecast_keys'] / r['blender_keys']:.2f}×" if "blender_keys" in r else "—"
        times = (
            f"{r['facecast_s']:.2f} s / {r['blender_s']:.2f} s"
            if "blender_s" in r
            else f"{r['facecast_s']:.2f} s"
        )
        lines.append(
            f"| {r['take']} ({r['frames']} frames, {r['channels']} moving channels) "
            f"| Blender's measured max ≤ {r['max_eps']:.4f} (asked {r['error']:g}) "
            f"| {r['facecast_keys']} ({r['numpy_keys']}) | "
            f"{r.get('blender_keys', '—')} | {r['rdp_keys']} | {ratio} | {times} |"
        )
    lines += [
        "",
        f"Speed: {n:,} frames × 45 channels ({n / 3600:g} min at 60 fps) at error 0.002: "
        f"{long_s:.2f} s with the {res.engine} engine, {res.keys_after:,} keys kept of "
        f"{res.keys_before:,}, measured max error {res.worst():.4f} (target ≤ 2 s); "
        f"the NumPy engine (no numba) {plain_s:.1f} s, {plain.keys_after:,} keys. "
        f"The first call in a process took {first_call_s:.2f} s (loading the compiled code; "
        "the very first run after installing also compiles it, about 8 s, once).",
    ]
    assert all(r["facecast_max_error_ok"] for r in rows)
    print("\n".join(lines))
    if args.write_readme:
        write_readme_block("simplify", lines)


if __name__ == "__main__":
    main()
