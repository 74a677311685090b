"""Exporters: one module per output format, and a registry by file ending."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from facecast.errors import FacecastError

__all__ = ["EXPORTERS", "export_take"]


def _glb(take, path):
    from facecast.export.gltf import write_glb

    return write_glb(take, path)


def _csv(take, path):
    from facecast.export.llfcsv import write_llf_csv

    return write_llf_csv(take, path)


def _bvh(take, path):
    from facecast.export.bvh import write_bvh

    return write_bvh(take, path)


def _json(take, path):
    from facecast.export.jsonfile import write_json

    return write_json(take, path)


def _interchange(take, path):
    from facecast.export.interchange import write_interchange

    return write_interchange(take, path)


#: file ending → (description, writer)
EXPORTERS: dict[str, tuple[str, Callable]] = {
    ".glb": (
        "glTF 2.0 binary: the face (normals, colours, materials, every shape), skinned neck, eyes",
        _glb,
    ),
    ".csv": ("Live Link Face take CSV of the raw frames", _csv),
    ".bvh": ("BVH motion of head, jaw and eyes", _bvh),
    ".json": ("JSON: metadata and rig curves", _json),
    ".fbx": (
        "FBX (Blender's exporter): character, shape keys, face board, animation",
        _interchange,
    ),
    ".usd": ("USD (Blender's exporter): UsdSkel blend-shape animation, time codes", _interchange),
    ".usdc": ("USD, binary crate", _interchange),
    ".usda": ("USD, text", _interchange),
}


def export_take(take, path: str | os.PathLike) -> Path:
    """Write a take in the format its file ending names."""
    suffix = Path(path).suffix.lower()
    if suffix not in EXPORTERS:
        raise FacecastError(
            f"unknown export format {suffix!r} (formats: {', '.join(EXPORTERS)})",
            file=os.fspath(path),
        )
    return EXPORTERS[suffix][1](take, path)
