"""glTF 2.0 binary (``.glb``): the MakeHuman face mesh with its morph targets, and the take as
morph-weight animation, plus animated head and eye nodes.

The mesh is the character's ``body`` part (helpers excluded), triangulated, in glTF's frame
(+Y up, +Z front: ``(x, y, z)_gltf = (x, z, −y)`` of facecast's Blender frame). Morph targets are
the shapes the rig's drivers move; their weights at every frame come from the take's curves
(capture + active layers) through the drivers. The head node rotates by the rig's head quaternion
and the eye nodes by the gaze; they carry no skin (a skeleton placeholder for other tools).
Checked with the Khronos ``gltf-validator`` in the tests.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np

from facecast.character.model import FaceModel
from facecast.errors import FacecastError, TakeError
from facecast.rig import load_rig
from facecast.rig.drivers import DriverMatrix
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["write_glb"]

FLOAT, UINT = 5126, 5125
CREDITS = (
    "MakeHuman hm08 base mesh and expression units, CC0; "
    "Face Units asset pack by Mika Suominen, CC0"
)


def _to_gltf(v: np.ndarray) -> np.ndarray:
    return np.stack([v[..., 0], v[..., 2], -v[..., 1]], axis=-1).astype(np.float32)


class _Buffer:
    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(
        self, arr: np.ndarray, type_: str, component: int, target: int | None = None, minmax=False
    ) -> int:
        raw = np.ascontiguousarray(arr).tobytes()
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.data += raw
        self.views.append(view)
        count = arr.shape[0]
        acc = {
            "bufferView": len(self.views) - 1,
            "componentType": component,
            "count": count,
            "type": type_,
        }
        if minmax:
            flat = arr.reshape(count, -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _euler_quat(pitch_deg: np.ndarray, yaw_deg: np.ndarray) -> np.ndarray:
    """glTF (x, y, z, w) of yaw about the up axis then pitch about x (eye rotations)."""
    p, y = np.radians(pitch_deg) / 2, np.radians(yaw_deg) / 2
    # q = R_y(yaw) · R_x(pitch) in glTF axes (up = +Y)
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([cy * sp, sy * cp, -sy * sp, cy * cp], axis=1).astype(np.float32)


def write_glb(
    take: Take, path: str | os.PathLike, model: FaceModel | None = None, fps: float | None = None
) -> Path:
    """Write ``take`` as a ``.glb`` (see module docstring).

    Raises
    ------
    TakeError
        The take has no curves (``facecast bake``), or its rig drives no shapes.
    """
    from facecast.anim.ops import sampled_table

    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")
    model = model or FaceModel.load()
    rig = load_rig(take.curves.meta.get("rig", "mhx-panel"))
    drivers = DriverMatrix.build(rig, model.shape_names)
    if not rig.drivers:
        raise TakeError(f"rig {rig.id} drives no shapes: nothing to animate")
    cols, table = sampled_table(take, fps)
    rate = fps or take.curves.fps
    values = np.zeros((len(table), len(rig.channels)), np.float32)
    for j, c in enumerate(rig.channels):
        if c in cols:
            values[:, j] = table[:, cols.index(c)]
    weights = drivers.shape_weights(values)
    used = sorted({model.index[d.shape] for d in rig.drivers})
    a = model.assets
    body = a.body
    keep = np.zeros(len(a.vertices), bool)
    keep[body] = True
    faces = a.faces[np.all((a.faces < 0) | keep[np.maximum(a.faces, 0)], axis=1)]
    tris = np.concatenate([faces[:, [0, 1, 2]], faces[faces[:, 3] >= 0][:, [0, 2, 3]]]).astype(
        np.uint32
    )
    remap = np.full(len(a.vertices), -1, np.int64)
    remap[body] = np.arange(len(body))
    tris = remap[tris].astype(np.uint32)
    buf = _Buffer()
    pos = buf.add(_to_gltf(a.vertices[body]), "VEC3", FLOAT, 34962, minmax=True)
    idx = buf.add(tris.reshape(-1), "SCALAR", UINT, 34963)
    targets = []
    for s in used:
        d = np.zeros((len(a.vertices), 3), np.float32)
        lo, hi = a.indptr[s], a.indptr[s + 1]
        d[a.indices[lo:hi]] = a.deltas[lo:hi]
        targets.append({"POSITION": buf.add(_to_gltf(d[body]), "VEC3", FLOAT, 34962, minmax=True)})
    names = [model.shape_names[s] for s in used]
    times = (np.arange(len(table)) / rate).astype(np.float32)
    t_acc = buf.add(times, "SCALAR", FLOAT, minmax=True)
    w_acc = buf.add(weights[:, used].astype(np.float32).reshape(-1), "SCALAR", FLOAT)
    samplers = [{"input": t_acc, "output": w_acc, "interpolation": "LINEAR"}]
    channels = [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]
    nodes = [{"name": "face", "mesh": 0}]
    if all(f"head.q{c}" in rig.index for c in "wxyz"):
        q = values[:, [rig.index[f"head.q{c}"] for c in "wxyz"]].astype(np.float64)
        q /= np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
        # the rig's quaternion is in the Blender frame; glTF axes map (x, y, z) → (x, z, −y)
        xyzw = np.stack([q[:, 1], q[:, 3], -q[:, 2], q[:, 0]], axis=1).astype(np.float32)
        nodes.append({"name": "head", "translation": [float(v) for v in _to_gltf(a.head_pivot)]})
        samplers.append(
            {"input": t_acc, "output": buf.add(xyzw, "VEC4", FLOAT), "interpolation": "LINEAR"}
        )
        channels.append(
            {"sampler": len(samplers) - 1, "target": {"node": len(nodes) - 1, "path": "rotation"}}
        )
    for k, side in enumerate(("L", "R")):
        names_e = (f"eye_{side}.pitch", f"eye_{side}.yaw")
        if all(n in rig.index for n in names_e):
            rot = _euler_quat(values[:, rig.index[names_e[0]]], values[:, rig.index[names_e[1]]])
            nodes.append(
                {
                    "name": f"eye_{side}",
                    "translation": [float(v) for v in _to_gltf(a.eye_centres[k])],
                }
            )
            samplers.append(
                {"input": t_acc, "output": buf.add(rot, "VEC4", FLOAT), "interpolation": "LINEAR"}
            )
            channels.append(
                {
                    "sampler": len(samplers) - 1,
                    "target": {"node": len(nodes) - 1, "path": "rotation"},
                }
            )
    gltf = {
        "asset": {"version": "2.0", "generator": "facecast", "copyright": CREDITS},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": [
            {
                "name": "face",
                "primitives": [
                    {"attributes": {"POSITION": pos}, "indices": idx, "targets": targets, "mode": 4}
                ],
                "weights": [0.0] * len(targets),
                "extras": {"targetNames": names},
            }
        ],
        "animations": [{"name": "take", "samplers": samplers, "channels": channels}],
        "buffers": [{"byteLength": len(buf.data)}],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    }
    js = json.dumps(gltf, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    bin_ = bytes(buf.data) + b"\x00" * (-len(buf.data) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    out = struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(js), 0x4E4F534A) + js
    out += struct.pack("<II", len(bin_), 0x004E4942) + bin_
    return write_atomic(path, out)
