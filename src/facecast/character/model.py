"""The face model: ``mesh = base + Σ weight · delta`` over the face region, vectorised.

The face region is every ``body`` vertex that some face shape moves (helpers are rendered as
separate objects and excluded). Shape deltas are held as one dense ``(S, 3R)`` float32 matrix over
the region, so a stack of F weight vectors is one matrix product (no per-vertex loop). Eyes
rotate about their joints from the gaze angles; the head region rotates about the neck joint
with the default rig's skin weights.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from facecast.character.assets import FaceAssets, load_assets

__all__ = ["REGIONS", "FaceModel"]

#: Face regions and the shape-name prefixes that define them.
REGIONS = {
    "brows": ("brow", "eyebrows"),
    "eyes": ("eye",),
    "mouth": ("mouth", "cheek", "nose"),
    "jaw": ("jaw",),
}


def _rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations by ``angle`` radians about coordinate axis 0, 1 or 2."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((len(angle), 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r[:, axis, axis] = 1.0
    r[:, i, i], r[:, i, j], r[:, j, i], r[:, j, j] = c, -s, s, c
    return r


@dataclass(eq=False)
class FaceModel:
    """Evaluate the character's face for stacks of shape weights.

    Attributes
    ----------
    assets : FaceAssets
    region : (R,) int32
        Vertex indices of the face region.
    base : (R, 3) float32
        Rest positions of the region, metres.
    deltas : (S, 3R) float32
        Every shape's offsets over the region.
    """

    assets: FaceAssets

    def __post_init__(self) -> None:
        a = self.assets
        body = np.zeros(len(a.vertices), bool)
        body[a.body] = True
        moved = np.zeros(len(a.vertices), bool)
        moved[a.indices[np.abs(a.deltas).max(axis=1) > 0]] = True
        self.region = np.flatnonzero(moved & body).astype(np.int32)
        where = np.full(len(a.vertices), -1, np.int64)
        where[self.region] = np.arange(len(self.region))
        s_of = np.repeat(np.arange(len(a.shape_names)), np.diff(a.indptr))
        keep = where[a.indices] >= 0
        dense = np.zeros((len(a.shape_names), len(self.region), 3), np.float32)
        dense[s_of[keep], where[a.indices[keep]]] = a.deltas[keep]
        self.deltas = dense.reshape(len(a.shape_names), -1)
        self.base = a.vertices[self.region].copy()
        self.index = {n: i for i, n in enumerate(a.shape_names)}

    @classmethod
    def load(cls, path: str | os.PathLike | None = None) -> FaceModel:
        """The model of the installed (or given) assets."""
        return cls(load_assets(path))

    @property
    def shape_names(self) -> tuple[str, ...]:
        return self.assets.shape_names

    def weights(self, named: dict[str, float] | None = None) -> np.ndarray:
        """A (S,) float32 weight vector from ``{shape: weight}``."""
        w = np.zeros(len(self.shape_names), np.float32)
        for name, value in (named or {}).items():
            w[self.index[name]] = value
        return w

    def evaluate(self, weights: np.ndarray) -> np.ndarray:
        """Face-region vertices for stacks of shape weights.

        Parameters
        ----------
        weights : (F, S) or (S,) float
            Shape weights in ``shape_names`` order.

        Returns
        -------
        (F, R, 3) float32
            Positions in metres (``(R, 3)`` for a single weight vector).
        """
        w = np.asarray(weights, dtype=np.float32)
        single = w.ndim == 1
        w = np.atleast_2d(w)
        out = (w @ self.deltas).reshape(len(w), -1, 3)
        out += self.base
        return out[0] if single else out

    def eyes(self, angles: np.ndarray) -> dict[str, np.ndarray]:
        """Helper-eye vertices rotated by the gaze.

        Parameters
        ----------
        angles : (F, 4) float
            Degrees: left pitch, left yaw, right pitch, right yaw (rig ``eye_*`` channels: pitch
            about X, yaw about Z, Blender frame).

        Returns
        -------
        dict
            ``{"L": (F, n, 3), "R": (F, n, 3)}`` positions in metres.
        """
        a = np.radians(np.atleast_2d(np.asarray(angles, dtype=np.float64)))
        out = {}
        for k, side in enumerate(("L", "R")):
            v = self.assets.vertices[self.assets.eye_indices[side]].astype(np.float64)
            c = self.assets.eye_centres[k]
            r = _rotation(2, a[:, 2 * k + 1]) @ _rotation(0, a[:, 2 * k])
            out[side] = (np.einsum("fij,nj->fni", r, v - c) + c).astype(np.float32)
        return out

    @cached_property
    def _head(self) -> tuple[np.ndarray, np.ndarray]:
        w = self.assets.head_weights[self.region].astype(np.float32)
        return w, self.assets.head_pivot.astype(np.float32)

    def rotate_head(self, verts: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
        """Rotate the face region about the neck joint, blended by the head skin weights.

        Parameters
        ----------
        verts : (F, R, 3) float32
        quaternion : (F, 4) float, w x y z (the rig's ``head`` channels, Blender frame)
        """
        q = np.atleast_2d(np.asarray(quaternion, dtype=np.float64))
        q = q / np.linalg.norm(q, axis=1, keepdims=True)
        w, x, y, z = q.T
        r = np.stack(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        ).transpose(2, 0, 1)
        weight, pivot = self._head
        rotated = np.einsum("fij,fnj->fni", r.astype(np.float32), verts - pivot) + pivot
        return verts + weight[None, :, None] * (rotated - verts)

    @cached_property
    def regions(self) -> dict[str, np.ndarray]:
        """Positions in the region arrays (into ``base``) of the brows, eyes, mouth and jaw.

        Each vertex belongs to the region whose face units move it most (summed |offset|).
        """
        mags = np.abs(self.deltas.reshape(len(self.shape_names), -1, 3)).sum(axis=2)
        names = list(REGIONS)
        score = np.zeros((len(names), mags.shape[1]), np.float32)
        for k, prefixes in enumerate(REGIONS.values()):
            rows = [
                i
                for i, (n, kind) in enumerate(
                    zip(self.shape_names, self.assets.shape_kind, strict=True)
                )
                if kind == "face-unit" and n.startswith(prefixes)
            ]
            score[k] = mags[rows].sum(axis=0)
        label = score.argmax(axis=0)
        return {
            n: np.flatnonzero((label == k) & (score.max(axis=0) > 0)) for k, n in enumerate(names)
        }
