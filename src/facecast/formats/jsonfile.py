"""A take as JSON: its metadata, its start timecode (``{"start", "fps"}`` or null), the rig
curves (keys, interpolation, handles, layers) and, with ``raw``, the raw frames — for scripts and
web tools."""

from __future__ import annotations

import json
import os
from pathlib import Path

from facecast.errors import FacecastError, TakeError
from facecast.formats.base import Format
from facecast.takes import Take
from facecast.textfiles import write_atomic

__all__ = ["FORMATS", "write_json"]


def write_json(take: Take, path: str | os.PathLike, raw: bool = False) -> Path:
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    if take.curves is None and not raw:
        raise TakeError("the take has no curves yet: run facecast bake first (or export --raw)")
    data: dict = {"format": "facecast.take-json", "version": 1, "meta": take.meta,
                  "timecode": take.timecode}  # fmt: skip
    if take.curves is not None:
        cs = take.curves
        data["curves"] = {
            "fps": cs.fps,
            "meta": cs.meta,
            "channels": {
                name: {k: v.tolist() for k, v in cs.channel(name).items()} for name in cs.channels
            },
        }
    if raw:
        f = take.frames
        data["raw"] = {
            "schema": f.schema.id,
            "channels": list(f.channels),
            "time": f.time.tolist(),
            "tracked": f.tracked.tolist(),
            "weights": f.weights.tolist(),
            "head_rotation": f.head_rotation.tolist(),
            "eyes": f.eyes.tolist(),
        }
    return write_atomic(path, json.dumps(data))


FORMATS = (Format("json", (".json",), "JSON: metadata and rig curves", write=write_json),)
