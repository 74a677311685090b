"""glTF 2.0 binary (``.glb``): the character as Blender shows it, with the take as animation.

What is in the file:

- **the face mesh** — the character's body with its upper lashes and teeth (the scene
  description ``facecast.character.scene``, the one Blender builds), triangulated, in glTF's frame
  (+Y up, +Z front: ``(x, y, z)_gltf = (x, z, −y)`` of facecast's Blender frame), with smooth
  **normals** (area-weighted), its **vertex colours** (``COLOR_0``: skin, lips, brows, the dark
  inside of the mouth) and a **material** with the skin's roughness;
- **every shape the character has** as a morph target (sparse accessors: only the vertices a
  shape moves are stored), named in ``mesh.extras.targetNames``; with ``arkit52=True`` exactly
  the 52 ARKit shapes under their standard names, in Apple's order;
- **a skin**: joints ``root`` and ``neck`` (the rig's head quaternion turns the neck joint about
  the head pivot; each vertex follows it by the character's neck weights), and the two eyeballs,
  with their iris and pupil colours, as meshes under ``eye_L``/``eye_R`` nodes that are children
  of the neck joint, so head turns and gaze show in any glTF viewer;
- **one animation** ``take``: the morph weights at every frame (capture + active layers through
  the rig's drivers), the neck rotation and the eye rotations, linear;
- ``scenes[0].extras.facecast``: frame rate, rig, mapping, and the take's start timecode where it
  has one (``timecode``, ``timecode_fps``).

Checked with the Khronos ``gltf-validator`` (0 errors, 0 warnings) and re-imported by Blender's
glTF importer in the tests.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np

from facecast.character.model import FaceModel
from facecast.errors import FacecastError, TakeError
from facecast.formats.base import Format
from facecast.rig import load_rig
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["FORMATS", "write_glb"]

FLOAT, UINT, USHORT = 5126, 5125, 5123
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
CREDITS = (
    "MakeHuman hm08 base mesh and expression units, CC0; "
    "Face Units asset pack by Mika Suominen, CC0"
)


def _to_gltf(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v)
    return np.stack([v[..., 0], v[..., 2], -v[..., 1]], axis=-1).astype(np.float32)


class _Buffer:
    """The binary chunk: buffer views and accessors appended in order."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, arr: np.ndarray, target: int | None = None) -> int:
        raw = np.ascontiguousarray(arr).tobytes()
        self.data += b"\x00" * (-len(self.data) % 4)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.data += raw
        self.views.append(view)
        return len(self.views) - 1

    def add(self, arr, type_: str, component: int, target=None, minmax=False, **extra) -> int:
        arr = np.asarray(arr)
        acc = {"bufferView": self.view(arr, target), "componentType": component,
               "count": int(arr.shape[0]), "type": type_, **extra}  # fmt: skip
        if minmax:
            flat = arr.reshape(len(arr), -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def sparse_vec3(self, full: np.ndarray) -> int:
        """A VEC3 float accessor of ``full`` (V, 3) storing only its non-zero rows."""
        full = np.asarray(full, np.float32)
        rows = np.flatnonzero(np.any(full != 0, axis=1)).astype(np.uint32)
        lo = np.minimum(full.min(axis=0), 0) if len(full) else np.zeros(3)
        hi = np.maximum(full.max(axis=0), 0) if len(full) else np.zeros(3)
        acc = {"componentType": FLOAT, "count": len(full), "type": "VEC3",
               "min": [float(v) for v in lo], "max": [float(v) for v in hi]}  # fmt: skip
        if len(rows):
            acc["sparse"] = {
                "count": len(rows),
                "indices": {"bufferView": self.view(rows), "componentType": UINT},
                "values": {"bufferView": self.view(full[rows])},
            }
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _triangles(loops, start, total) -> np.ndarray:
    """(T, 3) vertex indices of polygons given as loops (triangles and quads, fanned)."""
    loops, start, total = (np.asarray(a, np.int64) for a in (loops, start, total))
    if np.any((total < 3) | (total > 4)):
        raise FacecastError("the character has polygons other than triangles and quads")
    a, b, c = loops[start], loops[start + 1], loops[start + 2]
    quad = total == 4
    d = loops[start[quad] + 3]
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a[quad], c[quad], d], 1)])


def _normals(v: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Unit vertex normals: the sum of the adjacent triangles' area-weighted normals."""
    v = np.asarray(v, np.float64)
    fn = np.cross(v[tris[:, 1]] - v[tris[:, 0]], v[tris[:, 2]] - v[tris[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, tris[:, k], fn)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 1e-20, n / np.maximum(length, 1e-20), [0.0, 0.0, 1.0])
    return n.astype(np.float32)


def _euler_quat(pitch_deg: np.ndarray, yaw_deg: np.ndarray) -> np.ndarray:
    """glTF (x, y, z, w) of yaw about the up axis then pitch about x (eye rotations)."""
    p, y = np.radians(pitch_deg) / 2, np.radians(yaw_deg) / 2
    # q = R_y(yaw) · R_x(pitch) in glTF axes (up = +Y)
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([cy * sp, sy * cp, -sy * sp, cy * cp], axis=1).astype(np.float32)


def _primitive(buf: _Buffer, vertices, loops, start, total, colours, material: int) -> dict:
    tris = _triangles(loops, start, total)
    v = _to_gltf(vertices)
    n = _normals(v, tris)
    attrs = {
        "POSITION": buf.add(v, "VEC3", FLOAT, ARRAY_BUFFER, minmax=True),
        "NORMAL": buf.add(n, "VEC3", FLOAT, ARRAY_BUFFER),
    }
    if colours is not None:
        attrs["COLOR_0"] = buf.add(np.asarray(colours, np.float32), "VEC4", FLOAT, ARRAY_BUFFER)
    idx = buf.add(tris.astype(np.uint32).reshape(-1), "SCALAR", UINT, ELEMENT_ARRAY_BUFFER)
    return {"attributes": attrs, "indices": idx, "material": material, "mode": 4}


def _material(name: str, surface: dict) -> dict:
    return {
        "name": name,
        "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0],  # times COLOR_0
            "metallicFactor": 0.0,
            "roughnessFactor": float(surface.get("Roughness", 0.5)),
        },
    }


def _rig_values(take: Take, rig, fps: float | None) -> np.ndarray:
    """(F, C) the take's rig values (capture + active layers) at every frame, in ``rig``'s
    channel order (0 for a channel the take lacks)."""
    from facecast.anim.ops import sampled_table

    cols, table = sampled_table(take, fps)
    values = np.zeros((len(table), len(rig.channels)), np.float32)
    for j, c in enumerate(rig.channels):
        if c in cols:
            values[:, j] = table[:, cols.index(c)]
    return values


def _face_mesh(buf: _Buffer, sc, order: list[int], names: list[str]) -> dict:
    """The skinned face: body primitive, sparse morph targets (``order`` of the scene's shapes),
    joints root (0) and neck (1) weighted by the character's neck weights."""
    body = _primitive(buf, sc.vertices, sc.loops, sc.loop_start, sc.loop_total, sc.colours, 0)
    body["targets"] = [{"POSITION": buf.sparse_vec3(_to_gltf(sc.shape_offsets[s]))} for s in order]
    w = np.clip(np.asarray(sc.head_weights, np.float32), 0.0, 1.0)
    joints = np.zeros((len(w), 4), np.uint16)
    joints[:, 1] = w > 0  # a joint with zero weight is left at 0 (the validator's rule)
    zero = np.zeros_like(w)
    body["attributes"]["JOINTS_0"] = buf.add(joints, "VEC4", USHORT, ARRAY_BUFFER)
    body["attributes"]["WEIGHTS_0"] = buf.add(
        np.stack([1 - w, w, zero, zero], 1), "VEC4", FLOAT, ARRAY_BUFFER
    )
    return {"name": "face", "primitives": [body], "weights": [0.0] * len(order),
            "extras": {"targetNames": names}}  # fmt: skip


def _glb_bytes(gltf: dict, buf: _Buffer) -> bytes:
    js = json.dumps(gltf, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    bin_ = bytes(buf.data) + b"\x00" * (-len(buf.data) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    out = struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(js), 0x4E4F534A) + js
    return out + struct.pack("<II", len(bin_), 0x004E4942) + bin_


def write_glb(
    take: Take,
    path: str | os.PathLike,
    model: FaceModel | None = None,
    fps: float | None = None,
    arkit52: bool = False,
) -> Path:
    """Write ``take`` as a ``.glb`` (see module docstring); ``fps`` resamples the animation.

    Raises
    ------
    TakeError
        The take has no curves (``facecast bake``), or its rig drives no shapes.
    """
    from facecast.channels import get_schema
    from facecast.character.scene import character_scene

    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")
    model = model or FaceModel.load()
    rig = load_rig(take.curves.meta.get("rig", "mhx-panel"))
    if not rig.drivers:
        raise TakeError(f"rig {rig.id} drives no shapes: nothing to animate")
    wanted = get_schema("arkit52").channels if arkit52 else model.shape_names
    sc = character_scene(model, rig, wanted)
    values = _rig_values(take, rig, fps)
    rate = fps or take.curves.fps
    names = list(wanted) if arkit52 else list(sc.shapes)
    order = [sc.shapes.index(n) for n in names]

    buf = _Buffer()
    mats = [_material("skin", sc.materials.get("skin", {})),
            _material("eye", sc.materials.get("eye", {}))]  # fmt: skip
    meshes = [_face_mesh(buf, sc, order, names)]
    a = model.assets
    pivot = _to_gltf(a.head_pivot)
    nodes: list[dict] = [
        {"name": "face", "mesh": 0, "skin": 0},
        {"name": "root", "children": [2]},
        {"name": "neck", "translation": [float(v) for v in pivot], "children": []},
    ]
    ibm = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    ibm[1, 3, :3] = -pivot  # column-major: the translation is the last column
    skins = [{"joints": [1, 2], "skeleton": 1,
              "inverseBindMatrices": buf.add(ibm.reshape(2, 16), "MAT4", FLOAT)}]  # fmt: skip

    t_acc = buf.add((np.arange(len(values)) / rate).astype(np.float32), "SCALAR", FLOAT,
                    minmax=True)  # fmt: skip
    w_out = sc.shape_weights(values)[:, order].astype(np.float32).reshape(-1)
    samplers = [
        {"input": t_acc, "output": buf.add(w_out, "SCALAR", FLOAT), "interpolation": "LINEAR"}
    ]
    channels = [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]

    def animate(node: int, rotation: np.ndarray) -> None:
        out = buf.add(rotation.astype(np.float32), "VEC4", FLOAT)
        samplers.append({"input": t_acc, "output": out, "interpolation": "LINEAR"})
        channels.append(
            {"sampler": len(samplers) - 1, "target": {"node": node, "path": "rotation"}}
        )

    if all(f"head.q{c}" in rig.index for c in "wxyz"):
        q = values[:, [rig.index[f"head.q{c}"] for c in "wxyz"]].astype(np.float64)
        q /= np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
        # the rig's quaternion is in the Blender frame; glTF axes map (x, y, z) → (x, z, −y)
        animate(2, np.stack([q[:, 1], q[:, 3], -q[:, 2], q[:, 0]], axis=1))
    for k, side in enumerate(("L", "R")):
        centre = _to_gltf(a.eye_centres[k])
        v, loops, start, total = sc.eyes[side]
        prim = _primitive(buf, np.asarray(v) - a.eye_centres[k], loops, start, total,
                          sc.eye_colours.get(side), 1)  # fmt: skip
        meshes.append({"name": f"eye_{side}", "primitives": [prim]})
        nodes.append({"name": f"eye_{side}", "translation": [float(x) for x in centre - pivot],
                      "mesh": len(meshes) - 1})  # fmt: skip
        nodes[2]["children"].append(len(nodes) - 1)
        names_e = (f"eye_{side}.pitch", f"eye_{side}.yaw")
        if all(n in rig.index for n in names_e):
            animate(len(nodes) - 1, _euler_quat(values[:, rig.index[names_e[0]]],
                                                values[:, rig.index[names_e[1]]]))  # fmt: skip

    info = {"fps": float(rate), "rig": rig.id, "mapping": take.curves.meta.get("mapping"),
            "frames": len(values)}  # fmt: skip
    if take.timecode is not None:
        info.update(timecode=take.timecode["start"], timecode_fps=take.timecode["fps"])
    gltf = {
        "asset": {"version": "2.0", "generator": "facecast", "copyright": CREDITS},
        "scene": 0,
        "scenes": [{"nodes": [0, 1], "extras": {"facecast": info}}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": mats,
        "skins": skins,
        "animations": [{"name": "take", "samplers": samplers, "channels": channels}],
        "buffers": [{"byteLength": len(buf.data)}],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    }
    return write_atomic(path, _glb_bytes(gltf, buf))


FORMATS = (
    Format(
        "gltf-binary",
        (".glb",),
        "glTF 2.0 binary: the face (normals, colours, materials, every shape), skinned neck, eyes",
        write=write_glb,
    ),
)
