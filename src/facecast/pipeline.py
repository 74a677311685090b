"""File-level operations shared by the CLI, the extension and scripts: read a frame file,
retarget it, bake, simplify and re-track a take file, each written atomically and undoable where
it replaces a take."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from facecast.anim.bake import OneEuro
from facecast.anim.edit import History
from facecast.anim.ops import baked, simplified
from facecast.errors import FacecastError
from facecast.formats import TAKE_SUFFIXES, import_take, read_frames, take_output
from facecast.formats.rigcsv import write_rig_csv
from facecast.retarget.engine import Retargeter, RigFrames
from facecast.retarget.mapping import DEFAULT_MAPPING, Mapping
from facecast.rig import ControlRig
from facecast.takes import Take

__all__ = [
    "RetargetResult",
    "SimplifyReport",
    "bake_take",
    "baked_take",
    "pose_file",
    "retarget_file",
    "retrack",
    "simplify_take",
]


@dataclass(frozen=True)
class RetargetResult:
    """What :func:`retarget_file` did."""

    input: str
    output: Path
    schema: str
    frames: int
    untracked: int
    rig_frames: RigFrames


def retarget_file(
    input: str | os.PathLike,
    output: str | os.PathLike,
    mapping: Mapping | str | os.PathLike = DEFAULT_MAPPING,
    rig: ControlRig | str | os.PathLike | None = None,
) -> RetargetResult:
    """Read a frame file, retarget it and write the rig channels as CSV.

    Raises
    ------
    FacecastError
        Any bad input (file, row and column named), a bad mapping or rig, or an unwritable output;
        nothing is written then.
    """
    out = Path(output)
    if out.suffix.lower() != ".csv":
        raise FacecastError("the output must be a .csv file", file=str(out))
    retargeter = Retargeter(mapping, rig)  # validate mapping and rig before reading the input
    batch = read_frames(input)
    result = retargeter.process(batch)
    write_rig_csv(result, out)
    return RetargetResult(
        input=os.fspath(input),
        output=out,
        schema=batch.schema.id,
        frames=len(batch),
        untracked=int((~batch.tracked).sum()),
        rig_frames=result,
    )


def pose_file(path: str | os.PathLike):
    """Poses for ``facecast mapping evaluate --poses`` from a frame file (as ``facecast
    retarget`` reads it): :func:`facecast.retarget.error.poses_from_frames` of its frames."""
    from facecast.retarget.error import poses_from_frames

    return poses_from_frames(read_frames(path))


def bake_take(
    path: str | os.PathLike,
    fps: float = 30.0,
    mapping: str = DEFAULT_MAPPING,
    rig: str | None = None,
    filter: OneEuro | None = None,
    output: str | os.PathLike | None = None,
) -> Take:
    """Bake a take's raw frames onto the rig; writes the take (in place unless ``output``),
    keeping the layers of an earlier bake (:func:`facecast.anim.ops.baked`). ``path`` may be any
    frame file (:func:`~facecast.formats.import_take`); such a file is never written over: its
    take goes beside it (:func:`~facecast.formats.take_output`)."""
    out = baked(import_take(path), fps, mapping, rig, filter)
    History(output or take_output(path)).apply(out)  # undoable when it replaces a take
    return out


def baked_take(path: str | os.PathLike, fps: float = 30.0) -> Take:
    """The take a command that needs rig curves works on: a take as it is, any other frame file
    (a phone's take CSV, an ``.fsb``, ...) imported and baked in memory with the default mapping
    at ``fps`` (nothing is written)."""
    take = import_take(path)
    if take.curves is not None or Path(path).suffix.lower() in TAKE_SUFFIXES:
        return take
    return baked(take, fps, made_by="bake (in memory)")


@dataclass(frozen=True)
class SimplifyReport:
    take: Take
    keys_before: int
    keys_after: int
    max_error: float
    path: Path


def simplify_take(
    path: str | os.PathLike,
    max_error: float,
    align: bool = False,
    output: str | os.PathLike | None = None,
) -> SimplifyReport:
    """Simplify a baked take's curves within ``max_error`` rig units (measured at every frame);
    writes the take (undoable), in place unless ``output`` (never over a frame file)."""
    take = baked_take(path)
    try:
        res = simplified(take, max_error, align)
    except FacecastError as e:
        raise type(e)(e.message, file=os.fspath(path)) from None
    target = History(output or take_output(path)).apply(res.take)
    return SimplifyReport(res.take, res.keys_before, res.keys_after, res.max_error, target)


def retrack(video: str | os.PathLike, reference: str | os.PathLike | Take, **options):
    """Re-track a rendered ``video`` against the take (or any frame file) that drove it: the
    judge (:func:`facecast.evaluation.retrack.retrack_take`, which takes the same options)."""
    from facecast.evaluation.retrack import retrack_take

    take = reference if isinstance(reference, Take) else import_take(reference)
    name = "(a take in memory)" if isinstance(reference, Take) else os.fspath(reference)
    return retrack_take(video, take, reference_name=name, **options)
