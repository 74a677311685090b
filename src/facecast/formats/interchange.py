"""FBX and USD (``.fbx``, ``.usd``, ``.usdc``, ``.usda``) through Blender's own exporters, run in
the bpy wheel's Python by a headless job (``facecast_blender.interchange``): the character with
its shape keys and face board, the take's animation (capture and layers combined, baked to one
key per frame), and the take's start timecode as the ``facecast_timecode`` and
``facecast_timecode_fps`` properties of the body and the board."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from facecast.errors import FacecastError, TakeError
from facecast.formats.base import Format

__all__ = ["FORMATS", "SUFFIXES", "write_interchange"]

SUFFIXES = (".fbx", ".usd", ".usdc", ".usda")


def write_interchange(take, path: str | os.PathLike, assets: str | None = None) -> Path:
    """Write ``take`` (baked) as FBX or USD at ``path`` (by its ending); atomic."""
    from facecast.blenderjob import run_job

    path = Path(path).resolve()
    if path.suffix.lower() not in SUFFIXES:
        raise FacecastError(f"not an FBX or USD file name ({', '.join(SUFFIXES)})", file=str(path))
    if take.curves is None:
        raise TakeError("the take has no curves yet: run facecast bake first")
    with tempfile.TemporaryDirectory() as tmp:
        src = take.save(Path(tmp) / "take.fctake")
        run_job({"take": str(src), "export": str(path), "assets": assets})
    return path


FORMATS = (
    Format(
        "fbx",
        (".fbx",),
        "FBX (Blender's exporter): character, shape keys, face board, animation",
        write=write_interchange,
    ),
    Format(
        "usd",
        (".usd", ".usdc", ".usda"),
        "USD (Blender's exporter; .usdc binary, .usda text): UsdSkel blend shapes, time codes",
        write=write_interchange,
    ),
)
