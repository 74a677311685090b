"""Objective mapping error: the face driven directly by the tracker's weights against the face
driven through mapping + rig, per vertex, in millimetres (DESIGN.md §4).

*Directly*: the source pose's ARKit weights on the ARKit face units. *Through*: the same pose
retargeted (:class:`~facecast.retarget.engine.Retargeter`, every post-processing step of the
mapping), the rig values turned into shape weights by the rig's drivers, then the face model.
Both faces live on the same hm08 mesh, so the distance is meaningful.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from facecast.channels import conversion_matrix, get_schema
from facecast.character.model import FaceModel
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.retarget.engine import Retargeter
from facecast.retarget.mapping import Mapping
from facecast.rig import ControlRig
from facecast.rig.drivers import DriverMatrix

__all__ = ["ErrorReport", "PoseSet", "mapping_error", "poses_from_frames", "standard_poses"]


@dataclass(frozen=True)
class PoseSet:
    """Named source poses as ARKit weights (P, 52)."""

    names: tuple[str, ...]
    weights: np.ndarray
    kinds: tuple[str, ...]


def standard_poses() -> PoseSet:
    """Each ARKit shape alone at 1.0, the six EMFACS emotion prototypes of the demo, and the 15
    pairwise blends of the emotions (half of each)."""
    from facecast.emotions import EMOTIONS, prototypes

    schema = get_schema("arkit52")
    singles = np.eye(len(schema), dtype=np.float32)
    emo = np.zeros((len(EMOTIONS), len(schema)), np.float32)
    for i, e in enumerate(EMOTIONS):
        for name, w in prototypes()[e].items():
            emo[i, schema.index[name]] = w
    pairs = list(itertools.combinations(range(len(EMOTIONS)), 2))
    blends = np.stack([(emo[a] + emo[b]) / 2 for a, b in pairs])
    names = (
        list(schema.channels) + list(EMOTIONS) + [f"{EMOTIONS[a]}+{EMOTIONS[b]}" for a, b in pairs]
    )
    kinds = ["shape"] * len(schema) + ["emotion"] * len(EMOTIONS) + ["blend"] * len(pairs)
    return PoseSet(tuple(names), np.concatenate([singles, emo, blends]), tuple(kinds))


def poses_from_frames(batch: FrameBatch) -> PoseSet:
    """Poses from frames (any schema), converted to ARKit weights; each row is a pose named
    ``row N``. ``facecast.pipeline.pose_file`` reads them from a frame file."""
    w = batch.weights @ conversion_matrix(batch.schema, "arkit52")
    names = tuple(f"row {i + 1}" for i in range(len(batch)))
    return PoseSet(names, np.clip(w, 0, 1).astype(np.float32), ("custom",) * len(batch))


def _stats(d: np.ndarray) -> dict[str, float]:
    return {
        "mean_mm": float(d.mean()),
        "p95_mm": float(np.percentile(d, 95)),
        "max_mm": float(d.max()),
    }


@dataclass(frozen=True)
class ErrorReport:
    """Per-vertex distances (P, R) in mm and their summaries."""

    mapping: str
    rig: str
    poses: PoseSet
    distances: np.ndarray
    regions: dict[str, np.ndarray]

    @property
    def overall(self) -> dict[str, float]:
        return _stats(self.distances)

    def per_pose(self) -> list[dict[str, Any]]:
        return [
            {"pose": n, "kind": k, **_stats(self.distances[i])}
            for i, (n, k) in enumerate(zip(self.poses.names, self.poses.kinds, strict=True))
        ]

    def per_region(self) -> dict[str, dict[str, float]]:
        return {r: _stats(self.distances[:, idx]) for r, idx in self.regions.items() if len(idx)}

    def by_kind(self) -> dict[str, dict[str, float]]:
        kinds = np.array(self.poses.kinds)
        return {k: _stats(self.distances[kinds == k]) for k in dict.fromkeys(self.poses.kinds)}

    def to_dict(self) -> dict[str, Any]:
        """What ``facecast mapping evaluate --json`` prints."""
        return {
            "mapping": self.mapping,
            "rig": self.rig,
            "overall": self.overall,
            "by_kind": self.by_kind(),
            "regions": self.per_region(),
            "poses": self.per_pose(),
        }


def rig_faces(
    mapping: Mapping | str, rig: ControlRig | str | None, poses: PoseSet, model: FaceModel
) -> np.ndarray:
    """(P, R, 3) the face driven through mapping + rig for each pose."""
    r = Retargeter(mapping, rig)
    batch = FrameBatch(
        time=np.arange(len(poses.names), dtype=float), weights=poses.weights, schema="arkit52"
    )
    values = r.process(batch).values
    try:
        drivers = DriverMatrix.build(r.rig, model.shape_names)
    except FacecastError as e:
        raise FacecastError(f"cannot evaluate rig {r.rig.id}: {e}") from e
    if not r.rig.drivers:
        raise FacecastError(f"rig {r.rig.id} has no drivers to shapes: nothing to measure")
    return model.evaluate(drivers.shape_weights(values))


def direct_faces(poses: PoseSet, model: FaceModel) -> np.ndarray:
    """(P, R, 3) the face driven directly by the poses' ARKit weights on the face units."""
    w = np.zeros((len(poses.names), len(model.shape_names)), np.float32)
    cols = [model.index[n] for n in get_schema("arkit52").channels]
    w[:, cols] = poses.weights
    return model.evaluate(w)


def mapping_error(
    mapping: Mapping | str,
    rig: ControlRig | str | None = None,
    poses: PoseSet | None = None,
    model: FaceModel | None = None,
) -> ErrorReport:
    """Measure a mapping (see module docstring)."""
    model = model or FaceModel.load()
    poses = poses or standard_poses()
    r = Retargeter(mapping, rig)
    through = rig_faces(r.mapping, r.rig, poses, model)
    direct = direct_faces(poses, model)
    d = np.linalg.norm(direct - through, axis=2) * 1000.0
    return ErrorReport(r.mapping.id, r.rig.id, poses, d, model.regions)
