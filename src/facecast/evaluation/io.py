"""Read responses in any supported form: ``study.json``, a LimeSurvey export or a long CSV."""

from __future__ import annotations

import os
from pathlib import Path

from facecast.errors import DataFileError, InputFileError
from facecast.evaluation.design import StudyDesign, load_design
from facecast.evaluation.limesurvey import read_limesurvey_csv
from facecast.evaluation.longcsv import is_long_header, read_long_csv
from facecast.evaluation.responses import Responses, load_study

__all__ = ["read_responses"]


def read_responses(
    path: str | os.PathLike,
    design: StudyDesign | str | os.PathLike | None = None,
    *,
    allow_extra: bool = False,
) -> Responses:
    """Responses from a study file (which holds its design) or a CSV read with ``design``.

    A ``.json`` file is a study written by ``facecast eval import``; a CSV whose header names
    ``respondent, stimulus, scale, rating`` is a long CSV; any other CSV is a LimeSurvey export.
    """
    responses = _read(Path(path), design, allow_extra)
    if not len(responses.respondents):
        raise InputFileError("no respondents: nothing to analyse", file=os.fspath(path))
    return responses


def _read(p: Path, design, allow_extra: bool) -> Responses:
    """A study file, a long CSV or a LimeSurvey export, by what the file is."""
    if p.suffix.lower() == ".json":
        study = load_study(p)
        if design is not None:
            d = design if isinstance(design, StudyDesign) else load_design(design)
            if d.id != study.design.id:
                raise DataFileError(
                    f"the study was imported with design {study.design.id!r}, not {d.id!r}",
                    file=os.fspath(p),
                )
        return study
    if design is None:
        raise InputFileError("a CSV of responses needs --design", file=os.fspath(p))
    d = design if isinstance(design, StudyDesign) else load_design(design)
    if not p.is_file():
        raise InputFileError("no such file", file=os.fspath(p))
    head = p.read_bytes()[:4096].decode("utf-8-sig", errors="replace").splitlines()
    first = head[0] if head else ""
    if is_long_header([c.strip().strip('"') for c in first.split(",")]):
        return read_long_csv(p, d)
    return read_limesurvey_csv(p, d, allow_extra=allow_extra)
