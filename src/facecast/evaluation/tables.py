"""Contingency tables, normalisation, the ideal table and the generalised Jaccard coefficient.

Paper §5.3; specs/evaluation-method.md §2–§6. For each stimulus type T and intended emotion E,
``C[T, E]`` is an (emotions × levels) table: rows are the rated emotion (the design's table order),
columns the rating level, cells the number of ratings. Tables of every type are rescaled to the
reference type's row totals; the ideal table gives the whole row total to the top level of the
intended emotion's row and to level 0 of every other row. Tables are compared with
``J(x, y) = Σ min(x, y) / Σ max(x, y)`` over the tables serialised row by row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from facecast.evaluation.design import StudyDesign
from facecast.evaluation.responses import MISSING, Responses

__all__ = [
    "Tables",
    "build_tables",
    "compare",
    "ideal_tables",
    "jaccard",
    "normalise",
    "respondent_counts",
    "summary",
]

IDEAL = "ideal"


def jaccard(x: np.ndarray, y: np.ndarray, table_ndim: int = 2) -> np.ndarray:
    """Generalised Jaccard (Ruzicka) similarity ``Σ min / Σ max`` of tables.

    Parameters
    ----------
    x, y : (..., E, L) float, non-negative
        Tables (the last ``table_ndim`` axes; 1-D inputs are single vectors); leading axes
        broadcast, so a stack of tables gives a stack of coefficients.
    table_ndim : int
        How many trailing axes make one table (2 for tables, 1 for serialised vectors).

    Returns
    -------
    (...) float64
        NaN where both tables are all zero.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    k = min(table_ndim, x.ndim, y.ndim)
    axes = tuple(range(-k, 0))
    num = np.minimum(x, y).sum(axis=axes)
    den = np.maximum(x, y).sum(axis=axes)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def respondent_counts(responses: Responses) -> np.ndarray:
    """Per-respondent counts ``C[respondent, type, intended, rated, level]``.

    Returns
    -------
    (R, T, E, E, L) int32
        Types in ``design.types`` order; emotions in table order; levels from the lowest.
    """
    d = responses.design
    types = d.types
    n_r, n_t, n_e, n_l = len(responses.respondents), len(types), len(d.emotions), len(d.levels)
    t_of = np.array([types.index(s.type) for s in d.stimuli])
    e_of = np.array([d.emotion_index(s.emotion) for s in d.stimuli])
    r, s, e = np.nonzero(responses.ratings != MISSING)
    level = responses.ratings[r, s, e].astype(np.int64) - d.levels[0]
    flat = (((r * n_t + t_of[s]) * n_e + e_of[s]) * n_e + e) * n_l + level
    size = n_r * n_t * n_e * n_e * n_l
    return np.bincount(flat, minlength=size).astype(np.int32).reshape(n_r, n_t, n_e, n_e, n_l)


def normalise(counts: np.ndarray, reference: int) -> tuple[np.ndarray, np.ndarray]:
    """Rescale every table to the reference tables' row totals (paper §5.3).

    ``Ĉ[T, E, r, l] = C[T, E, r, l] · R[E, r] / N[T, E, r]``; rows without ratings stay 0.

    Parameters
    ----------
    counts : (..., T, E, E, L)
    reference : int
        Index of the reference type along the T axis.

    Returns
    -------
    normalised : (..., T, E, E, L) float64
    row_totals : (..., E, E) float64
        The reference tables' row totals ``R``.
    """
    counts = np.asarray(counts, dtype=np.float64)
    ref_tot = counts[..., reference, :, :, :].sum(axis=-1)
    n = counts.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(n > 0, ref_tot[..., None, :, :] / np.where(n > 0, n, 1.0), 0.0)
    return counts * scale[..., None], ref_tot


def ideal_tables(row_totals: np.ndarray, n_levels: int) -> np.ndarray:
    """Ideal tables: the intended emotion's row all at the top level, every other row at 0.

    Parameters
    ----------
    row_totals : (..., E, E)
        Reference row totals per intended emotion and rated row.
    n_levels : int

    Returns
    -------
    (..., E, E, L) float64
    """
    e = row_totals.shape[-1]
    out = np.zeros((*row_totals.shape, n_levels))
    eye = np.eye(e, dtype=bool)
    out[..., 0] = np.where(eye, 0.0, row_totals)
    out[..., -1] = np.where(eye, row_totals, 0.0)
    return out


@dataclass(frozen=True, eq=False)
class Tables:
    """The study's tables.

    Attributes
    ----------
    design : StudyDesign
    counts : (T, E, E, L) int64
        Raw counts per type and intended emotion.
    normalised : (T, E, E, L) float64
        Rescaled to the reference row totals (the reference tables unchanged).
    ideal : (E, E, L) float64
    row_totals : (E, E) float64
    """

    design: StudyDesign
    counts: np.ndarray
    normalised: np.ndarray
    ideal: np.ndarray
    row_totals: np.ndarray

    def table(self, kind: str, emotion: str, *, raw: bool = False) -> np.ndarray:
        """One (E, L) table: ``kind`` is a stimulus type or ``"ideal"``."""
        e = self.design.emotion_index(emotion)
        if kind == IDEAL:
            return self.ideal[e]
        t = self.design.types.index(kind)
        return (self.counts if raw else self.normalised)[t, e]


def _stack(design: StudyDesign, normalised: np.ndarray, ideal: np.ndarray, kind: str) -> np.ndarray:
    return ideal if kind == IDEAL else normalised[..., design.types.index(kind), :, :, :]


def compare(design: StudyDesign, normalised: np.ndarray, ideal: np.ndarray) -> np.ndarray:
    """J for every comparison of the design and every intended emotion.

    Parameters
    ----------
    normalised : (..., T, E, E, L)
    ideal : (..., E, E, L)

    Returns
    -------
    (..., P, E) float64
        P = ``len(design.comparisons)``.
    """
    return np.stack(
        [
            jaccard(_stack(design, normalised, ideal, a), _stack(design, normalised, ideal, b))
            for a, b in design.comparisons
        ],
        axis=-2,
    )


def build_tables(responses: Responses, counts: np.ndarray | None = None) -> Tables:
    """Tables from responses (or from precomputed per-respondent counts)."""
    d = responses.design
    if counts is None:
        counts = respondent_counts(responses)
    total = counts.sum(axis=0).astype(np.int64)
    normalised, row_totals = normalise(total, d.types.index(d.normalise_to))
    return Tables(d, total, normalised, ideal_tables(row_totals, len(d.levels)), row_totals)


def summary(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and population standard deviation (ddof = 0, as the paper's Table 3) over the last
    axis, ignoring NaN."""
    return np.nanmean(values, axis=-1), np.nanstd(values, axis=-1, ddof=0)
