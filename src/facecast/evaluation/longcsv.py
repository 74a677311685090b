"""A plain "long" ratings CSV for studies run outside LimeSurvey.

Columns (any order, names case-insensitive): ``respondent``, ``stimulus`` (a design stimulus id),
``scale`` (an emotion name or code, or ``word`` for the forced-choice answer), ``rating`` (a level,
or for ``word`` rows an emotion name or code); optional ``complete`` (0/1, the same on every row of
a respondent). Without ``complete``, a respondent is complete when every stimulus has every rating.
"""

from __future__ import annotations

import os

import numpy as np

from facecast.csvtable import check_row_lengths, read_table
from facecast.errors import InputFileError
from facecast.evaluation.design import StudyDesign
from facecast.evaluation.responses import MISSING, Responses

__all__ = ["LONG_COLUMNS", "is_long_header", "read_long_csv"]

LONG_COLUMNS = ("respondent", "stimulus", "scale", "rating")


def is_long_header(header: list[str]) -> bool:
    """True when a header row names the long format's columns."""
    return set(LONG_COLUMNS) <= {h.strip().lower() for h in header}


def read_long_csv(path: str | os.PathLike, design: StudyDesign) -> Responses:
    """Read a long ratings CSV (see module docstring).

    Raises
    ------
    InputFileError
        Missing columns, unknown stimuli or scales, ratings outside the levels, a rating given
        twice, inconsistent ``complete`` flags — naming row and column.
    """
    table = check_row_lengths(read_table(path))
    low = [h.lower() for h in table.header]
    for c in LONG_COLUMNS:
        if c not in low:
            raise InputFileError(f"missing column {c!r}", file=table.path, row=1)
    col = {c: low.index(c) for c in (*LONG_COLUMNS, "complete") if c in low}
    stim = {s.id: i for i, s in enumerate(design.stimuli)}
    scales = {}
    for i, e in enumerate(design.emotions):
        scales[e.name.lower()] = i
        scales[e.code.lower()] = i
    levels = {str(v): v for v in design.levels}
    order: dict[str, int] = {}
    cells: list[
        tuple[int, int, int, int, int]
    ] = []  # respondent, stimulus, scale (-1 word), value, line
    flags: dict[int, tuple[bool, int]] = {}

    def fail(message: str, line: int, column: str) -> InputFileError:
        return InputFileError(message, file=table.path, row=line, column=table.header[col[column]])

    for row, line in zip(table.rows, table.line_numbers, strict=True):
        rid = row[col["respondent"]].strip()
        if not rid:
            raise fail("empty respondent", line, "respondent")
        r = order.setdefault(rid, len(order))
        sid = row[col["stimulus"]].strip()
        if sid not in stim:
            raise fail(f"unknown stimulus {sid!r} (not in the design)", line, "stimulus")
        scale = row[col["scale"]].strip().lower()
        value = row[col["rating"]].strip()
        if scale == "word":
            if value.lower() not in scales:
                raise fail(f"unknown word {value!r}", line, "rating")
            cells.append((r, stim[sid], -1, scales[value.lower()], line))
        else:
            if scale not in scales:
                raise fail(f"unknown scale {row[col['scale']].strip()!r}", line, "scale")
            if value not in levels:
                lo, hi = design.levels[0], design.levels[-1]
                raise fail(f"rating {value!r} is not one of {lo}..{hi}", line, "rating")
            cells.append((r, stim[sid], scales[scale], levels[value], line))
        if "complete" in col:
            flag = row[col["complete"]].strip()
            if flag not in ("0", "1"):
                raise fail(f"complete must be 0 or 1, got {flag!r}", line, "complete")
            prev = flags.setdefault(r, (flag == "1", line))
            if prev[0] != (flag == "1"):
                raise fail(f"complete differs from row {prev[1]} for {rid!r}", line, "complete")
    n_r = len(order)
    ratings = np.full((n_r, len(design.stimuli), len(design.emotions)), MISSING, dtype=np.int16)
    words = np.full((n_r, len(design.stimuli)), MISSING, dtype=np.int16)
    seen: dict[tuple[int, int, int], int] = {}
    for r, s, e, v, line in cells:
        key = (r, s, e)
        if key in seen:
            raise InputFileError(
                f"given twice (first on row {seen[key]})",
                file=table.path,
                row=line,
                column="rating",
            )
        seen[key] = line
        if e < 0:
            words[r, s] = v
        else:
            ratings[r, s, e] = v
    if "complete" in col:
        complete = np.array([flags[r][0] for r in range(n_r)], dtype=bool)
    else:
        complete = (ratings != MISSING).all(axis=(1, 2))
    return Responses(
        design,
        tuple(order),
        complete,
        ratings,
        words,
        source={"format": "long-csv", "file": table.path},
    )
