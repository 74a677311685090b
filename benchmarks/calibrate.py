"""Which ARKit channels the judge can see on the character: ``facecast eval calibrate`` (each
channel alone, 0 → 1 → 0, Workbench at 320×240 through the bpy 4.5 wheel, re-tracked by
MediaPipe) on the shapes (``--direct``) and through the default mapping and the face board.

A reading, not a timing: the two sides are the same calibration take, and a channel the tracker
cannot see on the direct render cannot be judged on any mapping. With ``--write-readme`` the
calibration on the shapes is also kept as ``benchmarks/calibration-shapes.json``, which
``benchmarks/retrack.py`` gives the judge (``--calibration``) for its mean r over the channels
the tracker can see. Usage: ``python benchmarks/calibrate.py [--write-readme]``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import BLENDER, readme_args, require_blender, write_readme_block

#: the calibration on the shapes, kept for benchmarks/retrack.py
SHAPES = Path(__file__).resolve().parent / "calibration-shapes.json"


def calibrate(folder: Path, mapping: str | None) -> dict:
    cmd = [sys.executable, "-m", "facecast", "eval", "calibrate", str(folder), "--json"]
    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(BLENDER)}
    proc = subprocess.run(
        cmd + (["--mapping", mapping] if mapping else []), capture_output=True, text=True, env=env
    )
    if proc.returncode != 0:
        raise SystemExit(f"calibrate failed: {proc.stderr[-1000:]}")
    return json.loads(proc.stdout)


def main() -> None:
    args = readme_args(__doc__)
    from facecast.retarget import DEFAULT_MAPPING

    require_blender()
    with tempfile.TemporaryDirectory() as tmp:
        direct = calibrate(Path(tmp) / "direct", None)
        rig = calibrate(Path(tmp) / "rig", DEFAULT_MAPPING)
    # both sides read the same calibration take: the same channels in the same order
    assert list(direct["channels"]) == list(rig["channels"]), "the two takes differ"
    lines = [
        f"| channel | on the shapes: r | response | verdict | also rose (≥ 0.1) | through "
        f"`{DEFAULT_MAPPING}` and the board: r | response | verdict | also rose |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def also(c):
        return ", ".join(f"{k} {v:.2f}" for k, v in c["also"].items()) or "—"

    def resp(c):
        return "—" if c["response"] is None else f"{c['response']:.2f}"

    for name, d in direct["channels"].items():
        g = rig["channels"][name]
        lines.append(
            f"| {name} | {d['r']:+.2f} | {resp(d)} | {d['verdict']} | {also(d)} | {g['r']:+.2f} "
            f"| {resp(g)} | {g['verdict']} | {also(g)} |"
        )
    n = len(direct["channels"])
    lines += [
        "",
        f"On the shapes: {len(direct['seen'])} of {n} channels seen, {len(direct['faint'])} "
        f"faint, {len(direct['unseen'])} unseen (faces detected {direct['detected']:.0%}); "
        f"through `{DEFAULT_MAPPING}` and the board: {len(rig['seen'])} seen, "
        f"{len(rig['faint'])} faint, {len(rig['unseen'])} unseen "
        f"({rig['detected']:.0%}). Unseen on the shapes: {', '.join(direct['unseen']) or '—'}.",
    ]
    print("\n".join(lines))
    if args.write_readme:
        write_readme_block("calibrate", lines)
        made = (f"benchmarks/calibrate.py on {time.strftime('%Y-%m-%d')}: facecast eval "
                f"calibrate on the shapes, Workbench 320x240, bpy 4.5")  # fmt: skip
        SHAPES.write_text(json.dumps({**direct, "video": None, "made_by": made}, indent=1) + "\n")


if __name__ == "__main__":
    main()
