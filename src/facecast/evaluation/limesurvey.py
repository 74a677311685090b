"""LimeSurvey round trip: the survey structure as a tab-separated import file, and the response
CSV export read back by the codes facecast generated (specs/evaluation-method.md §10).

The survey follows the paper (§5.2): an introduction page, a page about the respondent, an
instructions page, then one page per video — all video pages share ``random_group = VIDEOS``, so
LimeSurvey shuffles their order per respondent. Each video page has an *Array (flexible labels)*
question (type ``F``; one subquestion per emotion scale, answers ``0``…``5``) and a *List (radio)*
question (type ``L``) for the forced-choice word.
"""

from __future__ import annotations

import csv
import io
import os
import re
from html import escape
from pathlib import Path

import numpy as np

from facecast.errors import DataFileError, InputFileError
from facecast.evaluation.design import StudyDesign
from facecast.evaluation.responses import MISSING, Responses
from facecast.textfiles import csv_rows, read_text, write_atomic

__all__ = [
    "FIXED_COLUMNS",
    "read_limesurvey_csv",
    "survey_tsv",
    "write_limesurvey_export",
    "write_survey",
]

#: Leading columns a LimeSurvey response export may carry (createFieldMap), plus the questions of
#: facecast's own introduction pages.
FIXED_COLUMNS = (
    "id", "submitdate", "lastpage", "startlanguage", "seed", "token", "startdate", "datestamp",
    "ipaddr", "refurl", "AGE", "EXP",
)  # fmt: skip
TSV_COLUMNS = (
    "class", "type/scale", "name", "relevance", "text", "help", "language", "validation",
    "mandatory", "other", "default", "same_default", "random_group", "random_order",
)  # fmt: skip
_HEADING = re.compile(r"^([A-Za-z][A-Za-z0-9]*)(?:\[([A-Za-z0-9]+)\]|_([A-Za-z0-9]+))?$")


def survey_tsv(design: StudyDesign, language: str = "en") -> str:
    """The survey structure in LimeSurvey's tab-separated import format (UTF-8 text, no BOM)."""
    rows: list[dict[str, str]] = []

    def add(cls: str, name: str, text: str = "", **kw: str) -> None:
        rows.append({"class": cls, "name": name, "text": text, **kw})

    for key, value in (
        ("format", "G"),
        ("language", language),
        ("anonymized", "Y"),
        ("savetimings", "Y"),
        ("showprogress", "Y"),
        ("allowprev", "N"),
    ):
        add("S", key, value)
    n = len(design.stimuli)
    add("SL", "surveyls_title", design.title, language=language)
    add(
        "SL",
        "surveyls_description",
        f"{n} short videos of facial expressions; about {max(1, round(n * 0.55))} minutes.",
        language=language,
    )
    add("SL", "surveyls_endtext", "Thank you for your time.", language=language)
    add("G", "Introduction", "", language=language)
    add(
        "Q",
        "INTRO",
        "<p>You will watch short videos of faces. For each video, rate how much the face "
        "expresses each of six emotions, then choose the one word that fits best.</p>"
        "<p>Your answers are anonymous.</p>",
        **{"type/scale": "X", "language": language, "mandatory": "N"},
    )
    add("G", "About you", "", language=language)
    add("Q", "AGE", "Your age", **{"type/scale": "N", "language": language, "mandatory": "N"})
    add(
        "Q",
        "EXP",
        "How much experience do you have with computers and video games?",
        **{"type/scale": "L", "language": language, "mandatory": "N"},
    )
    for i, text in enumerate(("none", "a little", "some", "a lot"), start=1):
        add("A", f"A{i}", text, **{"type/scale": "0", "language": language})
    add("G", "Instructions", "", language=language)
    add(
        "Q",
        "INSTR",
        "<p>Each video starts and ends with a neutral face. Rate every emotion from 0 (not at "
        "all) to 5 (very much). Several emotions may apply.</p>",
        **{"type/scale": "X", "language": language, "mandatory": "N"},
    )
    by_name = {e.name: e for e in design.emotions}
    lo, hi = design.levels[0], design.levels[-1]
    for s in design.stimuli:
        add("G", f"Video {s.code}", "", language=language, random_group="VIDEOS")
        video = f'<video src="{escape(s.file)}" controls autoplay playsinline width="640"></video>'
        add(
            "Q",
            s.code,
            f"{video}<p>{escape(design.rating_question)}</p>",
            **{"type/scale": "F", "language": language, "mandatory": "N"},
        )
        for name in design.display_order:
            e = by_name[name]
            add("SQ", e.code, e.label, **{"type/scale": "0", "language": language})
        for level in design.levels:
            label = str(level)
            if level == lo:
                label += " (not at all)"
            elif level == hi:
                label += " (very much)"
            add("A", str(level), label, **{"type/scale": "0", "language": language})
        add(
            "Q",
            s.word_code,
            escape(design.question),
            **{"type/scale": "L", "language": language, "mandatory": "Y", "random_order": "1"},
        )
        for e in design.emotions:
            add("A", e.code, e.name, **{"type/scale": "0", "language": language})
    out = io.StringIO()
    writer = csv.writer(out, delimiter="\t", lineterminator="\n", quoting=csv.QUOTE_MINIMAL)
    writer.writerow(TSV_COLUMNS)
    for row in rows:
        writer.writerow([row.get(c, "") for c in TSV_COLUMNS])
    return out.getvalue()


def write_survey(design: StudyDesign, path: str | os.PathLike) -> Path:
    """Write the survey structure file (UTF-8 with BOM, as LimeSurvey's TSV import expects)."""
    return write_atomic(path, "\ufeff" + survey_tsv(design), DataFileError)


def _columns(design: StudyDesign) -> tuple[dict[str, tuple[int, int]], dict[str, int]]:
    """Rating column code → (stimulus, scale) and word column code → stimulus, uppercased keys."""
    ratings, words = {}, {}
    for si, s in enumerate(design.stimuli):
        for ei, e in enumerate(design.emotions):
            ratings[f"{s.code}[{e.code}]".upper()] = (si, ei)
        words[s.word_code.upper()] = si
    return ratings, words


def _canonical(cell: str) -> str:
    m = _HEADING.match(cell)
    if not m:
        return cell.upper()
    sub = m.group(2) or m.group(3)
    return f"{m.group(1)}[{sub}]".upper() if sub else m.group(1).upper()


def read_limesurvey_csv(
    path: str | os.PathLike, design: StudyDesign, *, sep: str = ";", allow_extra: bool = False
) -> Responses:
    """Read a LimeSurvey response export (question-code headings, answer codes).

    Accepts a BOM, quoted or unquoted cells, empty cells as missing, bracket (``V01[HAP]``) or
    ExpressionScript (``V01_HAP``) headings, and rows in any order; ``submitdate`` empty means
    incomplete.

    Raises
    ------
    InputFileError
        Wrong separator, missing or unknown columns, duplicated response ids, ratings outside the
        levels, unknown answer codes — naming the row and column. Nothing is returned partially.
    """
    shown = os.fspath(path)
    text = read_text(path)
    rows = csv_rows(text, shown, sep)
    if not rows:
        raise InputFileError("empty file (no header row)", file=shown)
    header = [c.strip() for c in rows[0][1]]
    if len(header) == 1:
        other = next((s for s in (",", "\t", ";") if s != sep and s in header[0]), None)
        hint = f" (the header is {other!r}-separated)" if other else ""
        raise InputFileError(
            f"not a {sep!r}-separated LimeSurvey response export{hint}", file=shown, row=1
        )
    rating_cols, word_cols = _columns(design)
    fixed = {c.upper() for c in FIXED_COLUMNS}
    where: dict[str, int] = {}
    for j, cell in enumerate(header):
        key = _canonical(cell)
        if key in where:
            raise InputFileError("column appears twice", file=shown, row=1, column=cell)
        if key not in rating_cols and key not in word_cols and key not in fixed and not allow_extra:
            raise InputFileError(
                "unknown column (not a code of this design; --allow-extra ignores such columns)",
                file=shown,
                row=1,
                column=cell,
            )
        where[key] = j
    for need in ("ID", "SUBMITDATE"):
        if need not in where:
            raise InputFileError(f"missing column {need.lower()!r}", file=shown, row=1)
    for code in [*rating_cols, *word_cols]:
        if code not in where:
            raise InputFileError(
                f"missing column {code!r} (the export does not match the design)",
                file=shown,
                row=1,
            )
    body = rows[1:]
    n_r, n_s, n_e = len(body), len(design.stimuli), len(design.emotions)
    ratings = np.full((n_r, n_s, n_e), MISSING, dtype=np.int16)
    words = np.full((n_r, n_s), MISSING, dtype=np.int16)
    complete = np.zeros(n_r, dtype=bool)
    ids: list[str] = []
    seen: dict[str, int] = {}
    levels = {str(v): v for v in design.levels}
    word_codes = {e.code.upper(): i for i, e in enumerate(design.emotions)}
    id_col, sub_col = where["ID"], where["SUBMITDATE"]
    rating_idx = [(where[c], si, ei) for c, (si, ei) in rating_cols.items()]
    word_idx = [(where[c], si) for c, si in word_cols.items()]
    for r, (line, cells) in enumerate(body):
        if len(cells) != len(header):
            raise InputFileError(
                f"has {len(cells)} cells, the header has {len(header)}", file=shown, row=line
            )
        rid = cells[id_col].strip()
        if not rid:
            raise InputFileError("empty response id", file=shown, row=line, column=header[id_col])
        if rid in seen:
            raise InputFileError(
                f"response id {rid!r} appears twice (first on row {seen[rid]})",
                file=shown,
                row=line,
                column=header[id_col],
            )
        seen[rid] = line
        ids.append(rid)
        complete[r] = bool(cells[sub_col].strip())
        for j, si, ei in rating_idx:
            value = cells[j].strip()
            if not value:
                continue
            level = levels.get(value)
            if level is None:
                raise InputFileError(
                    f"rating {value!r} is not one of {design.levels[0]}..{design.levels[-1]} "
                    "(export answer codes, not texts)",
                    file=shown,
                    row=line,
                    column=header[j],
                )
            ratings[r, si, ei] = level
        for j, si in word_idx:
            value = cells[j].strip()
            if not value:
                continue
            w = word_codes.get(value.upper())
            if w is None:
                raise InputFileError(
                    f"unknown answer code {value!r} (expected one of "
                    f"{', '.join(e.code for e in design.emotions)})",
                    file=shown,
                    row=line,
                    column=header[j],
                )
            words[r, si] = w
    return Responses(
        design,
        tuple(ids),
        complete,
        ratings,
        words,
        source={"format": "limesurvey-csv", "file": shown},
    )


def write_limesurvey_export(
    responses: Responses, path: str | os.PathLike, *, sep: str = ";"
) -> Path:
    """Write responses as LimeSurvey writes its CSV export: BOM, ``;``, every value quoted, CRLF,
    an extra CRLF at the end; question columns in survey-structure order."""
    design = responses.design
    header = ["id", "submitdate", "lastpage", "startlanguage", "seed"]
    order = [design.emotion_index(n) for n in design.display_order]
    for s in design.stimuli:
        header += [f"{s.code}[{design.emotions[e].code}]" for e in order] + [s.word_code]
    n_pages = 3 + len(design.stimuli)
    out = io.StringIO()
    writer = csv.writer(out, delimiter=sep, quoting=csv.QUOTE_ALL, lineterminator="\r\n")
    writer.writerow(header)
    for r, rid in enumerate(responses.respondents):
        seen = int(
            ((responses.ratings[r] != MISSING).any(axis=1) | (responses.words[r] != MISSING)).sum()
        )
        row = [
            rid,
            "2015-01-01 00:00:00" if responses.complete[r] else "",
            str(n_pages if responses.complete[r] else 3 + seen),
            "en",
            str(1000 + r),
        ]
        for si in range(len(design.stimuli)):
            row += ["" if (v := responses.ratings[r, si, e]) == MISSING else str(v) for e in order]
            w = responses.words[r, si]
            row.append("" if w == MISSING else design.emotions[w].code)
        writer.writerow(row)
    return write_atomic(path, "\ufeff" + out.getvalue() + "\r\n", DataFileError)
