"""The study design file: emotions, rating levels, stimuli and the forced-choice question.

A design is versioned JSON (``format: facecast.study-design``, ``version: 1``; reference in
``docs/formats.md``). It also fixes the codes facecast uses in the LimeSurvey survey it generates
(question ``V01``… per video, ``W01``… for the word, subquestions ``HAP``, ``ANG``… per scale), so
exported responses map back to stimuli and scales by code.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, ConfigDict, Field, Strict

from facecast.errors import DataFileError
from facecast.models import FrozenModel, Name, Text, validate
from facecast.textfiles import check_format, read_json, write_atomic

__all__ = [
    "EKMAN",
    "Emotion",
    "Stimulus",
    "StudyDesign",
    "load_design",
    "paper_design",
    "parse_design",
]

FORMAT = "facecast.study-design"
VERSION = 1

#: The six Ekman emotions in the paper's table order (paper §5.3, Table 2).
EKMAN = ("happiness", "anger", "disgust", "surprise", "fear", "sadness")
#: The order the paper's survey showed the six scales (paper §5.2).
PAPER_DISPLAY_ORDER = ("happiness", "surprise", "fear", "sadness", "anger", "disgust")
_LABELS = {
    "happiness": "happy",
    "anger": "angry",
    "disgust": "disgusted",
    "surprise": "surprised",
    "fear": "scared",
    "sadness": "sad",
}
_CODE = re.compile(r"^[A-Za-z][A-Za-z0-9]{0,19}$")


@dataclass(frozen=True)
class Emotion:
    """One rated emotion: its name, its code (subquestion and answer code) and its label."""

    name: str
    code: str
    label: str


@dataclass(frozen=True)
class Stimulus:
    """One video: its type (reference, live, rendered, …), intended emotion, performer."""

    id: str
    file: str
    type: str
    emotion: str
    performer: str
    code: str
    word_code: str


@dataclass(frozen=True, eq=False)
class StudyDesign:
    """A validated study design (see module docstring)."""

    id: str
    title: str
    emotions: tuple[Emotion, ...]
    display_order: tuple[str, ...]
    levels: tuple[int, ...]
    stimuli: tuple[Stimulus, ...]
    question: str
    rating_question: str
    normalise_to: str
    comparisons: tuple[tuple[str, str], ...]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def emotion_names(self) -> tuple[str, ...]:
        """Emotion names in table order (rows of every contingency table)."""
        return tuple(e.name for e in self.emotions)

    @property
    def types(self) -> tuple[str, ...]:
        """Stimulus types in order of first appearance."""
        return tuple(dict.fromkeys(s.type for s in self.stimuli))

    def emotion_index(self, name: str) -> int:
        """Row of an emotion in the tables."""
        return self.emotion_names.index(name)

    def to_dict(self) -> dict[str, Any]:
        """The design as JSON-ready data in the file format."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "id": self.id,
            "title": self.title,
            **self.meta,
            "emotions": [{"name": e.name, "code": e.code, "label": e.label} for e in self.emotions],
            "display_order": list(self.display_order),
            "levels": list(self.levels),
            "question": self.question,
            "rating_question": self.rating_question,
            "normalise_to": self.normalise_to,
            "comparisons": [list(c) for c in self.comparisons],
            "stimuli": [
                {
                    "id": s.id,
                    "file": s.file,
                    "type": s.type,
                    "emotion": s.emotion,
                    "performer": s.performer,
                    "code": s.code,
                    "word_code": s.word_code,
                }
                for s in self.stimuli
            ],
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the design file atomically."""
        return write_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n", DataFileError)


def _fail(path: str, where: str, message: str) -> DataFileError:
    return DataFileError(message, file=path, column=where)


def _emotion_code(code: str | None) -> str | None:
    if code is not None and not re.fullmatch(r"[A-Za-z0-9]{1,5}", code):
        raise ValueError(f"{code!r}: 1-5 letters or digits (LimeSurvey codes)")
    return code


def _question_code(code: str | None) -> str | None:
    if code is not None and not _CODE.match(code):
        raise ValueError(f"{code!r}: letters and digits, starting with a letter")
    return code


def _not_ideal(kind: str) -> str:
    if kind == "ideal":
        raise ValueError("'ideal' is reserved for the ideal table")
    return kind


def _consecutive(levels: tuple[int, ...]) -> tuple[int, ...]:
    if (
        levels != tuple(range(levels[0], levels[0] + len(levels)))
        or levels[0] < 0
        or (levels[-1] > 99999)
    ):
        raise ValueError("must be consecutive non-negative integers, e.g. [0, 1, 2, 3, 4, 5]")
    return levels


class _EmotionModel(FrozenModel):
    name: Name
    code: Annotated[Name | None, AfterValidator(_emotion_code)] = None
    label: Name | None = None


def _named(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value  # "anger" is {"name": "anger"}


class _StimulusModel(FrozenModel):
    model_config = ConfigDict(frozen=True, extra="allow")

    id: Name
    type: Annotated[Name, AfterValidator(_not_ideal)]
    emotion: Text
    file: Text = ""
    performer: Text = ""
    code: Annotated[Name | None, AfterValidator(_question_code)] = None
    word_code: Annotated[Name | None, AfterValidator(_question_code)] = None


class _DesignFile(FrozenModel):
    model_config = ConfigDict(frozen=True, extra="allow")

    format: Text
    version: int
    id: Name
    title: Text | None = None
    emotions: Annotated[
        tuple[Annotated[_EmotionModel, BeforeValidator(_named)], ...], Field(min_length=2)
    ] = tuple(_EmotionModel(name=n) for n in EKMAN)
    display_order: tuple[Text, ...] | None = None
    levels: Annotated[
        tuple[Annotated[int, Strict()], ...], Field(min_length=2), AfterValidator(_consecutive)
    ] = (0, 1, 2, 3, 4, 5)
    stimuli: Annotated[tuple[_StimulusModel, ...], Field(min_length=1)]
    question: Name = (
        "If you had to choose one word that qualifies the expression, what would it be?"
    )
    rating_question: Name = (
        "How much does the face in the video express each emotion? (0 = not at all, 5 = fully)"
    )
    normalise_to: Text | None = None
    comparisons: tuple[tuple[Text, Text], ...] | None = None


def _once(path: str, field_: str, what: str, values: list[str]) -> None:
    dup = {v for v in values if values.count(v) > 1}
    if dup:
        raise _fail(path, field_, f"{what} {sorted(dup)[0]!r} is used twice")


def parse_design(data: Any, path: str) -> StudyDesign:
    """Validate a design given as parsed JSON; ``path`` names it in errors."""
    check_format(data, path, FORMAT, VERSION, DataFileError, "study design")
    doc = validate(_DesignFile, data, path, DataFileError)
    emotions = tuple(
        Emotion(e.name, e.code or e.name[:3].upper(), e.label or _LABELS.get(e.name, e.name))
        for e in doc.emotions
    )
    names = [e.name for e in emotions]
    _once(path, "emotions", "emotion name", names)
    _once(path, "emotions", "emotion code", [e.code.upper() for e in emotions])
    default_order = [n for n in PAPER_DISPLAY_ORDER if n in names]
    display = doc.display_order or (default_order if len(default_order) == len(names) else names)
    if sorted(display) != sorted(names):
        raise _fail(path, "display_order", "must list every emotion once")
    stimuli = []
    for i, st in enumerate(doc.stimuli):
        if st.emotion not in names:
            raise _fail(path, f"stimuli[{i}].emotion", f"{st.emotion!r} is not one of the emotions")
        code, word = st.code or f"V{i + 1:02d}", st.word_code or f"W{i + 1:02d}"
        stimuli.append(Stimulus(st.id, st.file, st.type, st.emotion, st.performer, code, word))
    _once(path, "stimuli", "stimulus id", [st.id for st in stimuli])
    _once(path, "stimuli", "stimulus code",
          [c.upper() for st in stimuli for c in (st.code, st.word_code)])  # fmt: skip
    types = list(dict.fromkeys(st.type for st in stimuli))
    normalise_to = doc.normalise_to or ("reference" if "reference" in types else types[0])
    if normalise_to not in types:
        raise _fail(
            path, "normalise_to", f"{normalise_to!r} is not a stimulus type ({', '.join(types)})"
        )
    default_pairs = [("ideal", t) for t in types] + (
        [("live", "rendered")] if {"live", "rendered"} <= set(types) else []
    )
    comparisons = doc.comparisons if doc.comparisons is not None else tuple(default_pairs)
    for i, pair in enumerate(comparisons):
        if any(p not in [*types, "ideal"] for p in pair):
            raise _fail(path, f"comparisons[{i}]", f"must be two of: ideal, {', '.join(types)}")
    return StudyDesign(
        id=doc.id,
        title=doc.title if doc.title is not None else doc.id,
        emotions=emotions,
        display_order=tuple(display),
        levels=doc.levels,
        stimuli=tuple(stimuli),
        question=doc.question,
        rating_question=doc.rating_question,
        normalise_to=normalise_to,
        comparisons=tuple(comparisons),
        meta=dict(doc.model_extra or {}),
    )


def load_design(path: str | os.PathLike) -> StudyDesign:
    """Load and validate a design file.

    Raises
    ------
    DataFileError
        Missing file, bad JSON, or a field that fails validation (named in the message).
    """
    return parse_design(read_json(path, DataFileError, "no such design file"), os.fspath(path))


def paper_design(video_folder: str = "videos") -> StudyDesign:
    """The paper's design: 6 reference videos (DaFEx actress) + 4 subjects × 6 emotions, live and
    rendered (54 videos; paper §5.1). File names are placeholders under ``video_folder``."""
    stimuli = [
        {"id": f"ref-{e[:3]}", "type": "reference", "emotion": e, "performer": "DaFEx actor 1"}
        for e in EKMAN
    ]
    for kind in ("live", "rendered"):
        for subject in ("U5", "U6", "U8", "U10"):
            stimuli += [
                {
                    "id": f"{kind}-{subject}-{e[:3]}",
                    "type": kind,
                    "emotion": e,
                    "performer": subject,
                }
                for e in EKMAN
            ]
    for s in stimuli:
        s["file"] = f"{video_folder}/{s['id']}.mp4"
    return parse_design(
        {
            "format": FORMAT,
            "version": VERSION,
            "id": "nunnari-heloir-2015",
            "title": "Emotion recognition on live and rendered facial performances",
            "stimuli": stimuli,
        },
        "paper design",
    )
