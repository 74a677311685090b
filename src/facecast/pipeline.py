"""File-level operations shared by the CLI and scripts: read frames, retarget, write."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from facecast.errors import FacecastError
from facecast.export.rigcsv import write_rig_csv
from facecast.retarget.engine import Retargeter, RigFrames
from facecast.retarget.mapping import DEFAULT_MAPPING, Mapping
from facecast.rig import ControlRig
from facecast.sources import read_frames

__all__ = ["RetargetResult", "pose_file", "retarget_file"]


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
