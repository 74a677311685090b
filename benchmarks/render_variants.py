"""The judge on other renders of the same takes: is 5 of 6 a property of the benchmark's render?

The demo take and the held-out one (as in ``benchmarks/retrack.py``), baked with the default
mapping, rendered through the face board in several ways and re-tracked by the same judge:

- Workbench at 320×240 (the judge benchmark's render, the baseline of this run);
- Workbench at 640×480;
- Cycles at 320×240 with its default 16 samples (the Principled BSDF skin);
- Workbench at 320×240 on the character without the face-unit gains
  (``facecast.character.assets.FACE_UNIT_GAINS`` undone: the CC0 shapes as their data has them),
  baked with the same mapping: what the gains do, measured in the same run. The un-gained
  character is a packed asset file written for this run only; facecast's character is not
  changed.

Each row: mean r over the moving channels, the emotions recognised of 6 and which were missed,
the virtual respondent's J, the render's frames/s. About an hour here (Cycles renders 0.3–0.4
frames/s on two cores).

Usage: ``python benchmarks/render_variants.py [--write-readme]``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import missed, readme_args, render_take, require_blender, write_readme_block

#: (label, engine, size, without the face-unit gains)
VARIANTS = (
    ("Workbench 320×240 (the judge benchmark's)", "workbench", "320x240", False),
    ("Workbench 640×480", "workbench", "640x480", False),
    ("Cycles 320×240, 16 samples", "cycles", "320x240", False),
    ("Workbench 320×240, without the face-unit gains", "workbench", "320x240", True),
)


def ungained(out: Path) -> Path:
    """The character's assets packed with every face-unit gain undone."""
    from facecast.character.assets import FACE_UNIT_GAINS, load_assets, pack_assets

    packed = pack_assets(out.with_name("plain.npz"))
    pack_assets(out, gains=False)
    a, b = load_assets(packed), load_assets(out)  # the file loads and differs as meant
    for name, gain in FACE_UNIT_GAINS.items():
        i, d = a.shape(name)
        j, e = b.shape(name)
        assert np.array_equal(i, j) and np.allclose(d, gain * e, atol=1e-6), name
    i, d = a.shape("jawOpen")
    assert np.array_equal(d, b.shape("jawOpen")[1])  # the shapes without a gain are untouched
    return out


def main() -> None:
    args = readme_args(__doc__)
    from facecast.demo.performance import held_out, six_emotions
    from facecast.pipeline import bake_take, retrack
    from facecast.retarget import DEFAULT_MAPPING
    from facecast.takes import Take

    require_blender()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        no_gain_assets = ungained(tmp / "ungained.npz")
        for name, make in (("demo", six_emotions), ("held-out", held_out)):
            batch, segments = make()
            raw = tmp / f"{name}.fctake"
            labels = [[s.start, s.end, s.emotion] for s in segments]
            Take.from_frames(batch, meta={"labels": labels}).save(raw)
            take = tmp / f"{name}_baked.fctake"
            bake_take(raw, 30.0, DEFAULT_MAPPING, output=take)
            for k, (label, engine, size, no_gains) in enumerate(VARIANTS):
                video = tmp / f"{name}_{k}.mp4"
                secs = render_take(take, video, size, engine=engine,
                                   assets=no_gain_assets if no_gains else None)  # fmt: skip
                r = retrack(video, take)
                rows[name, k] = (r, r.frames / secs)
                print(f"{name} / {label}: {r.frames / secs:.2f} frames/s, mean r {r.mean_r:.3f}, "
                      f"recognised {r.recognised}/6 {r.emotions}, J {r.jaccard:.3f}",
                      flush=True)  # fmt: skip
    lines = [
        f"| render (`{DEFAULT_MAPPING}`, through the board) | demo: mean r | recognised | missed "
        "| J | held-out: mean r | recognised | missed | J | render frames/s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, (label, *_) in enumerate(VARIANTS):
        cells = []
        for name in ("demo", "held-out"):
            r, _ = rows[name, k]
            cells.append(f"{r.mean_r:.3f} | {r.recognised} | {missed(r)} | {r.jaccard:.3f}")
        fps = (rows["demo", k][1] + rows["held-out", k][1]) / 2
        lines.append(f"| {label} | {' | '.join(cells)} | {fps:.2f} |")
    print("\n".join(lines))
    if args.write_readme:
        write_readme_block("variants", lines)


if __name__ == "__main__":
    main()
