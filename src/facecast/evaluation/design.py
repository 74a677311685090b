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
from typing import Any

from facecast.errors import DataFileError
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


def _text(path: str, where: str, value: Any, default: str | None = None) -> str:
    if value is None and default is not None:
        return default
    if not isinstance(value, str) or not value.strip():
        raise _fail(path, where, "must be a non-empty string")
    return value


def parse_design(data: Any, path: str) -> StudyDesign:
    """Validate a design given as parsed JSON; ``path`` names it in errors."""
    check_format(data, path, FORMAT, VERSION, DataFileError, "study design")
    did = _text(path, "id", data.get("id"))
    raw_em = data.get("emotions", list(EKMAN))
    if not isinstance(raw_em, list) or len(raw_em) < 2:
        raise _fail(path, "emotions", "must list at least two emotions")
    emotions = []
    for i, e in enumerate(raw_em):
        where = f"emotions[{i}]"
        if isinstance(e, str):
            e = {"name": e}
        if not isinstance(e, dict):
            raise _fail(path, where, "must be a name or {name, code, label}")
        name = _text(path, f"{where}.name", e.get("name"))
        code = _text(path, f"{where}.code", e.get("code"), name[:3].upper())
        if not re.fullmatch(r"[A-Za-z0-9]{1,5}", code):
            raise _fail(
                path, f"{where}.code", f"{code!r}: 1-5 letters or digits (LimeSurvey codes)"
            )
        label = _text(path, f"{where}.label", e.get("label"), _LABELS.get(name, name))
        emotions.append(Emotion(name, code, label))
    names = [e.name for e in emotions]
    for what, values in (("name", names), ("code", [e.code.upper() for e in emotions])):
        dup = {v for v in values if values.count(v) > 1}
        if dup:
            raise _fail(path, "emotions", f"emotion {what} {sorted(dup)[0]!r} is used twice")
    default_order = [n for n in PAPER_DISPLAY_ORDER if n in names]
    display = data.get(
        "display_order", default_order if len(default_order) == len(names) else names
    )
    if not isinstance(display, list) or sorted(display) != sorted(names):
        raise _fail(path, "display_order", "must list every emotion once")
    levels = data.get("levels", [0, 1, 2, 3, 4, 5])
    if (
        not isinstance(levels, list)
        or len(levels) < 2
        or any(isinstance(v, bool) or not isinstance(v, int) for v in levels)
        or levels != list(range(levels[0], levels[0] + len(levels)))
        or levels[0] < 0
        or levels[-1] > 99999
    ):
        raise _fail(
            path, "levels", "must be consecutive non-negative integers, e.g. [0, 1, 2, 3, 4, 5]"
        )
    raw_st = data.get("stimuli")
    if not isinstance(raw_st, list) or not raw_st:
        raise _fail(path, "stimuli", "must list the videos")
    stimuli = []
    for i, s in enumerate(raw_st):
        where = f"stimuli[{i}]"
        if not isinstance(s, dict):
            raise _fail(path, where, "must be an object")
        sid = _text(path, f"{where}.id", s.get("id"))
        stype = _text(path, f"{where}.type", s.get("type"))
        if stype == "ideal":
            raise _fail(path, f"{where}.type", "'ideal' is reserved for the ideal table")
        emotion = s.get("emotion")
        if emotion not in names:
            raise _fail(path, f"{where}.emotion", f"{emotion!r} is not one of the emotions")
        code = _text(path, f"{where}.code", s.get("code"), f"V{i + 1:02d}")
        word = _text(path, f"{where}.word_code", s.get("word_code"), f"W{i + 1:02d}")
        for key, c in (("code", code), ("word_code", word)):
            if not _CODE.match(c):
                raise _fail(
                    path, f"{where}.{key}", f"{c!r}: letters and digits, starting with a letter"
                )
        stimuli.append(
            Stimulus(
                id=sid,
                file=str(s.get("file", "")),
                type=stype,
                emotion=emotion,
                performer=str(s.get("performer", "")),
                code=code,
                word_code=word,
            )
        )
    for what, values in (
        ("id", [s.id for s in stimuli]),
        ("code", [c.upper() for s in stimuli for c in (s.code, s.word_code)]),
    ):
        dup = {v for v in values if values.count(v) > 1}
        if dup:
            raise _fail(path, "stimuli", f"stimulus {what} {sorted(dup)[0]!r} is used twice")
    types = list(dict.fromkeys(s.type for s in stimuli))
    normalise_to = data.get("normalise_to", "reference" if "reference" in types else types[0])
    if normalise_to not in types:
        raise _fail(
            path, "normalise_to", f"{normalise_to!r} is not a stimulus type ({', '.join(types)})"
        )
    default_pairs = [["ideal", t] for t in types] + (
        [["live", "rendered"]] if {"live", "rendered"} <= set(types) else []
    )
    comparisons = data.get("comparisons", default_pairs)
    if not isinstance(comparisons, list):
        raise _fail(path, "comparisons", "must be a list of [type, type] pairs")
    for i, pair in enumerate(comparisons):
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or any(p not in [*types, "ideal"] for p in pair)
        ):
            raise _fail(path, f"comparisons[{i}]", f"must be two of: ideal, {', '.join(types)}")
    known = {
        "format", "version", "id", "title", "emotions", "display_order", "levels", "stimuli",
        "question", "rating_question", "normalise_to", "comparisons",
    }  # fmt: skip
    return StudyDesign(
        id=did,
        title=str(data.get("title", did)),
        emotions=tuple(emotions),
        display_order=tuple(display),
        levels=tuple(levels),
        stimuli=tuple(stimuli),
        question=_text(
            path,
            "question",
            data.get("question"),
            "If you had to choose one word that qualifies the expression, what would it be?",
        ),
        rating_question=_text(
            path,
            "rating_question",
            data.get("rating_question"),
            "How much does the face in the video express each emotion? (0 = not at all, 5 = fully)",
        ),
        normalise_to=normalise_to,
        comparisons=tuple((a, b) for a, b in comparisons),
        meta={k: v for k, v in data.items() if k not in known},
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
