"""Blender benchmark: bulk baking of a take into the face board's action, against per-frame
``keyframe_insert`` in the same run, and render speed per engine — through the bpy wheels.

Bulk: 10 minutes at 60 fps of the 39 ``mhx-panel`` channels (1.4 M keys) written by the
extension (``keyframe_points.add`` + ``foreach_set``). Baseline: the same channels keyed with
``keyframe_insert`` frame by frame, as the paper's add-on recorded; over the first minute only
(its cost per key grows with the curve's length, so the 10-minute figure extrapolated from it is a
lower bound), next to the bulk path on the same minute. Render: frames/s at 640×480 of the
character with a take, for Workbench, EEVEE and Cycles (16 samples, CPU), the first frame
(shader compilation) not timed; and Workbench's frame time with each kind of cavity shading,
alternating in one process (``blender_cavity.py``), as a ratio to world-space cavity.

Both sides are checked: the bulk action evaluates to the values it was given (20 frames, 10
channels) and equals the keyframe_insert action at 30 frames of every channel; each is timed once
(one pass is minutes for keyframe_insert). A render run must report every frame it was asked.

Targets (issue 6): 10 minutes at 60 fps into the action ≤ 3 s, ≥ 50× faster than keyframe_insert.
Usage: ``python benchmarks/blender.py [--write-readme] [--render-frames N]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, write_readme_block

VERSIONS = {"4.5": ROOT / ".venv-blender/bin/python", "5.0": ROOT / ".venv-blender5/bin/python"}
BULK = ROOT / "tests/blender/blender_bulk.py"
CAVITY = Path(__file__).resolve().parent / "blender_cavity.py"


def _run_json(argv: list[str], payload: dict, what: str) -> dict:
    """Run a bpy script with ``payload`` as JSON on stdin; its last stdout line, parsed."""
    proc = subprocess.run(argv, input=json.dumps(payload), capture_output=True, text=True)
    last = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-2000:]
    if proc.returncode != 0 or not last.startswith("{"):
        raise SystemExit(f"{what} failed: {last}")
    return json.loads(last)


def bulk(python: Path, minutes: float, insert_frames: int) -> dict:
    job = {"minutes": minutes, "fps": 60, "insert_frames": insert_frames}
    return _run_json([str(python), str(BULK)], job, "bulk keying")


def render_speed(python: Path, take: Path, engine: str, frames: int) -> float:
    job = {"take": str(take), "frames_only": frames, "engine": engine, "size": [640, 480]}
    r = _run_json([str(python), "-m", "facecast_blender.headless"], job, f"render {engine}")
    assert r["render_frames"] == frames, r  # every frame asked was rendered
    return r["render_frames"] / r["render_s"]


def cavity_speed(python: Path, take: Path, rounds: int) -> dict:
    """Workbench's frame time per cavity kind, alternating in one process (blender_cavity.py)."""
    return _run_json([str(python), str(CAVITY)], {"take": str(take), "rounds": rounds}, "cavity")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--render-frames", type=int, default=10)
    ap.add_argument("--cavity-rounds", type=int, default=4)
    args = ap.parse_args()
    from facecast.demo.performance import six_emotions
    from facecast.pipeline import bake_take
    from facecast.takes import Take

    lines = [
        "| Blender | 10 min × 60 fps into the action (1.4 M keys) | keyframe_insert, first minute "
        "| bulk, same minute | ratio, same minute | ratio, 10 min (lower bound) |",
        "|---|---|---|---|---|---|",
    ]
    renders, cavity = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        take = Path(tmp) / "demo.fctake"
        Take.from_frames(six_emotions()[0]).save(take)
        bake_take(take, 30.0, "paper")
        for version, python in VERSIONS.items():
            if not python.exists():
                lines.append(f"| {version} | not installed (make blender-env) | | | | |")
                continue
            long = bulk(python, 10, 0)
            minute = bulk(python, 1, 3600)
            # the bulk path holds the values it was given, and keyframe_insert made the same curves
            assert long["check_max_diff"] < 1e-5 and minute["check_max_diff"] < 1e-5, minute
            assert minute["agree_max_diff"] < 1e-5, minute
            assert minute["insert_keys"] == 3600 * minute["channels"], minute
            assert long["keys"] == long["frames"] * long["channels"], long
            per_key = minute["insert_s"] / minute["insert_keys"]
            same = minute["insert_s"] / minute["bulk_s"]
            lower = per_key * long["keys"] / long["bulk_s"]
            lines.append(
                f"| {version} | {long['bulk_s']:.2f} s | {minute['insert_s']:.1f} s "
                f"({minute['insert_keys']:,} keys) | {minute['bulk_s']:.3f} s | {same:.0f}× "
                f"| ≥ {lower:.0f}× |"
            )
            row = [version]
            for engine in ("workbench", "eevee", "cycles"):
                n = args.render_frames if engine == "workbench" else max(2, args.render_frames // 5)
                row.append(f"{render_speed(python, take, engine, n):.2f}")
            renders.append(row)
            cavity[version] = cavity_speed(python, take, args.cavity_rounds)
    lines += [
        "",
        "Render speed at 640×480 (frames/s, the character with the demo take, CPU, 2 cores; "
        "Cycles at 16 samples):",
        "",
        "| Blender | Workbench | EEVEE | Cycles |",
        "|---|---|---|---|",
    ]
    lines += [f"| {' | '.join(r)} |" for r in renders]
    lines += [
        "",
        "Workbench's cavity shading at 640×480, seconds per frame (median of "
        f"{args.cavity_rounds} alternating rounds of 6 frames) and the time against world-space "
        "cavity in the same round; `render` uses screen-space (`render.CAVITY`):",
        "",
        "| Blender | world-space | screen-space | off |",
        "|---|---|---|---|",
    ]
    for version, c in cavity.items():
        kinds = ("WORLD", "SCREEN", "OFF")
        cells = [f"{c[k]['s_per_frame']:.3f} s ({c[k]['ratio']:.2f})" for k in kinds]
        lines.append(f"| {version} | {' | '.join(cells)} |")
    print("\n".join(lines))
    if args.write_readme:
        write_readme_block("blender", lines)


if __name__ == "__main__":
    main()
