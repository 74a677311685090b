"""Character benchmarks: face-model evaluation and the automatic mapping solve.

- evaluation: frames per second of ``FaceModel.evaluate`` on the face region (dense deltas, one
  matrix product) for 2,000 random weight vectors of all 86 shapes, one core, against the same
  evaluation through the sparse CSR deltas (scipy) and a per-shape loop of numpy adds, in the
  same run;
- solve: seconds for ``solve_geometric`` over the full ARKit set (bounded least squares per shape),
  against one unconstrained ``numpy.linalg.lstsq`` of all shapes at once on the same design matrix.

Both sides are checked before the figures are written: the three evaluations agree to 0.1 mm,
and the unconstrained fit's residual is at most the bounded solve's for every shape (it is the
optimum of the same problem without bounds or ridge). Every side is timed with ``best``.

Targets (issue 4): evaluation ≥ 2,000 frames/s; solve ≤ 60 s. Usage:
``python benchmarks/character.py [--write-readme]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from facecast.character import FaceModel
from facecast.retarget.error import mapping_error
from facecast.retarget.solve import solve_geometric
from facecast.rig import load_rig
from facecast.rig.drivers import DriverMatrix

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best, write_readme_block


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    model = FaceModel.load()
    rng = np.random.default_rng(0)
    w = rng.random((args.frames, len(model.shape_names))).astype(np.float32)
    csr = sp.csr_matrix(model.deltas)
    small = w[:200]

    def loop():
        out = np.repeat(model.base.reshape(1, -1), len(small), axis=0)
        for s in range(len(model.shape_names)):
            out += small[:, s : s + 1] * model.deltas[s]
        return out

    with threadpool_limits(1):
        # the three sides agree before any is timed
        dense = model.evaluate(w).reshape(len(w), -1)
        sparse = (csr.T @ w.T).T + model.base.reshape(1, -1)
        gap = max(float(np.abs(dense - sparse).max()), float(np.abs(dense[:200] - loop()).max()))
        assert gap < 1e-4, f"the evaluations disagree by {gap} m"
        dense_t = best(lambda: model.evaluate(w))
        sparse_t = best(lambda: (csr.T @ w.T).T + model.base.reshape(1, -1))
        loop_t = best(loop) * len(w) / len(small)
        solved = {}
        solve_t = best(lambda: solved.update(m=solve_geometric(model)), 1)
        rig = load_rig("mhx-panel")
        pos, neg = DriverMatrix.build(rig, model.shape_names).linear_parts()
        nc = rig.n_control_channels
        design = (np.concatenate([pos[:nc], neg[:nc]]) @ model.deltas).T
        target = model.deltas[:52].T
        lstsq = {}
        lstsq_t = best(lambda: lstsq.update(x=np.linalg.lstsq(design, target, rcond=None)[0]), 1)
    # same problem: the unconstrained optimum fits each shape at least as well as the bounded,
    # ridged solve does (its rows read back as control values, split into + and − parts)
    u = np.zeros((nc, 52))
    col = {n: j for j, n in enumerate(model.shape_names[:52])}
    for e in solved["m"].entries:
        for a, v in zip("xyz", e.offset, strict=True):
            ch = f"{e.control}.{a}"
            if e.source in col and ch in rig.index and rig.index[ch] < nc:
                u[rig.index[ch], col[e.source]] += v
    fit = design @ np.concatenate([np.maximum(u, 0), np.maximum(-u, 0)])
    r_bounded = np.linalg.norm(fit - target, axis=0)
    r_lstsq = np.linalg.norm(design @ lstsq["x"] - target, axis=0)
    assert (r_lstsq <= r_bounded + 1e-9).all(), "lstsq is not a lower bound: not the same problem"
    fps = args.frames / dense_t
    lines = [
        "| measurement | result | baseline (same run) | ratio | target |",
        "|---|---|---|---|---|",
        f"| face-model evaluation, {len(model.region)} face-region vertices, 86 shapes | "
        f"{fps:,.0f} frames/s | sparse CSR {args.frames / sparse_t:,.0f} frames/s; per-shape loop "
        f"{args.frames / loop_t:,.0f} frames/s | "
        f"{sparse_t / dense_t:.1f}× / {loop_t / dense_t:.1f}× | ≥ 2,000 frames/s |",
        f"| mapping solve, full ARKit set (50 bounded least squares) | {solve_t:.2f} s | "
        f"one unconstrained lstsq {lstsq_t:.3f} s (its fit, a lower bound, "
        f"{float(r_lstsq.sum() / r_bounded.sum()):.2f}× the residual) | {solve_t / lstsq_t:.0f}× "
        "| ≤ 60 s |",
    ]
    table = [
        "",
        "| mapping | mean mm | p95 mm | max mm | emotions mean mm |",
        "|---|---|---|---|---|",
    ]
    for name in ("paper", "auto"):
        r = mapping_error(name, model=model)
        o, e = r.overall, r.by_kind()["emotion"]
        cells = (o["mean_mm"], o["p95_mm"], o["max_mm"], e["mean_mm"])
        table.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in cells) + " |")
    regions = ["", "| region | paper mean / p95 mm | auto mean / p95 mm |", "|---|---|---|"]
    rp, ra = (
        mapping_error("paper", model=model).per_region(),
        mapping_error("auto", model=model).per_region(),
    )
    for k in rp:
        paper = f"{rp[k]['mean_mm']:.3f} / {rp[k]['p95_mm']:.3f}"
        auto = f"{ra[k]['mean_mm']:.3f} / {ra[k]['p95_mm']:.3f}"
        regions.append(f"| {k} | {paper} | {auto} |")
    out = lines + table + regions
    print("\n".join(out))
    if args.write_readme:
        write_readme_block("character", out)


if __name__ == "__main__":
    main()
