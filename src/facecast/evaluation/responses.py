"""Survey responses as dense arrays, and the study file that stores them (``study.json``).

``ratings[r, s, e]`` is respondent r's rating of stimulus s on emotion scale e (table order), or
−1 where it is missing; ``words[r, s]`` is the index of the forced-choice word, or −1. A
respondent is *complete* when LimeSurvey recorded a submit date (or, for long CSVs, when every
stimulus has every rating).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from facecast.errors import DataFileError, EvaluationError
from facecast.evaluation.design import StudyDesign, parse_design
from facecast.textfiles import read_json, write_atomic

__all__ = ["MISSING", "Responses", "load_study"]

MISSING = -1
FORMAT = "facecast.study-responses"
VERSION = 1


@dataclass(frozen=True, eq=False)
class Responses:
    """All answers of a study.

    Attributes
    ----------
    design : StudyDesign
    respondents : tuple of str
        Response ids, one per row.
    complete : (R,) bool
    ratings : (R, S, E) int16
        Levels, or ``MISSING``; scales in the design's table order.
    words : (R, S) int16
        Index into ``design.emotions`` of the chosen word, or ``MISSING``.
    source : dict
        Where the answers came from.
    """

    design: StudyDesign
    respondents: tuple[str, ...]
    complete: np.ndarray
    ratings: np.ndarray
    words: np.ndarray
    source: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        r, s, e = len(self.respondents), len(self.design.stimuli), len(self.design.emotions)
        ratings = np.asarray(self.ratings, dtype=np.int16)
        words = np.asarray(self.words, dtype=np.int16)
        complete = np.asarray(self.complete, dtype=bool)
        if ratings.shape != (r, s, e) or words.shape != (r, s) or complete.shape != (r,):
            raise EvaluationError(
                f"responses must be ratings (R, S, E) = {(r, s, e)}, words (R, S), complete (R,); "
                f"got {ratings.shape}, {words.shape}, {complete.shape}"
            )
        lo, hi = self.design.levels[0], self.design.levels[-1]
        bad = (ratings != MISSING) & ((ratings < lo) | (ratings > hi))
        if bad.any():
            raise EvaluationError(f"ratings outside {lo}..{hi}")
        if ((words != MISSING) & ((words < 0) | (words >= e))).any():
            raise EvaluationError("word indices outside the emotions")
        object.__setattr__(self, "ratings", ratings)
        object.__setattr__(self, "words", words)
        object.__setattr__(self, "complete", complete)
        object.__setattr__(self, "respondents", tuple(self.respondents))

    def subset(self, keep: np.ndarray) -> Responses:
        """The responses of the respondents selected by a boolean mask or index array."""
        keep = np.asarray(keep)
        idx = np.flatnonzero(keep) if keep.dtype == bool else keep
        return Responses(
            self.design,
            tuple(self.respondents[i] for i in idx),
            self.complete[idx],
            self.ratings[idx],
            self.words[idx],
            self.source,
        )

    @property
    def n_ratings(self) -> int:
        """Number of ratings given (cells that are not missing)."""
        return int((self.ratings != MISSING).sum())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready study data: the design, the respondents and their answers."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "design": self.design.to_dict(),
            "source": self.source,
            "respondents": [
                {
                    "id": rid,
                    "complete": bool(self.complete[i]),
                    "ratings": self.ratings[i].tolist(),
                    "words": self.words[i].tolist(),
                }
                for i, rid in enumerate(self.respondents)
            ],
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write ``study.json`` atomically."""
        return write_atomic(path, json.dumps(self.to_dict()) + "\n", DataFileError)


def load_study(path: str | os.PathLike) -> Responses:
    """Read a ``study.json`` written by :meth:`Responses.save`."""
    shown = os.fspath(path)
    data = read_json(path, DataFileError, "no such study file")
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
        raise DataFileError(f"not a version-{VERSION} {FORMAT} file", file=shown, column="format")
    design = parse_design(data.get("design"), f"{shown} (design)")
    rows = data.get("respondents", [])
    try:
        return Responses(
            design=design,
            respondents=tuple(str(r["id"]) for r in rows),
            complete=np.array([bool(r["complete"]) for r in rows], dtype=bool),
            ratings=np.array([r["ratings"] for r in rows], dtype=np.int16).reshape(
                len(rows), len(design.stimuli), len(design.emotions)
            ),
            words=np.array([r["words"] for r in rows], dtype=np.int16).reshape(
                len(rows), len(design.stimuli)
            ),
            source=dict(data.get("source", {})),
        )
    except (KeyError, TypeError, ValueError, EvaluationError) as e:
        raise DataFileError(f"malformed respondents: {e}", file=shown, column="respondents") from e
