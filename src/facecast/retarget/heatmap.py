"""A picture of the face coloured by a mapping's error for one pose (front and side view)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from facecast.character.model import FaceModel
from facecast.errors import FacecastError
from facecast.retarget.error import mapping_error, standard_poses
from facecast.textfiles import replacing

__all__ = ["write_heatmap"]


def write_heatmap(
    path: str | os.PathLike,
    mapping: str = "paper",
    pose: str = "happiness",
    rig: str | None = None,
    model: FaceModel | None = None,
) -> tuple[Path, dict[str, float]]:
    """Write a PNG of the face-region vertices coloured by error (mm) for ``pose``."""
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    poses = standard_poses()
    if pose not in poses.names:
        raise FacecastError(
            f"unknown pose {pose!r} (poses: the 52 ARKit names, the six emotions, A+B blends)"
        )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise FacecastError("the heat-map needs matplotlib: pip install 'facecast[eval]'") from e
    model = model or FaceModel.load()
    report = mapping_error(mapping, rig, poses, model)
    i = poses.names.index(pose)
    d = report.distances[i]
    v = model.base
    fig, axes = plt.subplots(1, 2, figsize=(9, 5))
    order = np.argsort(d)
    vmax = max(float(d.max()), 0.5)
    for ax, (a, b, title) in zip(axes, ((0, 2, "front"), (1, 2, "side")), strict=True):
        x = v[order, a] if a == 0 else -v[order, a]
        sc = ax.scatter(x, v[order, b], c=d[order], s=3, cmap="inferno", vmin=0, vmax=vmax)
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.axis("off")
    fig.colorbar(sc, ax=axes, label="error (mm)", shrink=0.8)
    fig.suptitle(
        f"{report.mapping} on {report.rig}, pose {pose}: "
        f"mean {d.mean():.2f} mm, max {d.max():.1f} mm"
    )
    try:
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=100, format="png")
    finally:
        plt.close(fig)
    return path, {"mean_mm": float(d.mean()), "max_mm": float(d.max())}
