"""Statistics of a study: respondent screening, Krippendorff's alpha, complete vs incomplete
respondents, and respondent-cluster bootstrap intervals for every J (evaluation-method.md §7–§9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

from facecast.errors import EvaluationError
from facecast.evaluation.responses import MISSING, Responses
from facecast.evaluation.tables import compare, ideal_tables, normalise, respondent_counts

__all__ = [
    "Bootstrap",
    "Screening",
    "alpha_report",
    "bootstrap_jaccard",
    "complete_vs_incomplete",
    "krippendorff_alpha",
    "screen_respondents",
    "tost_welch",
]

SCREEN_RULES = ("word_in_top", "word_is_unique_top", "word_is_intended")


@dataclass(frozen=True)
class Screening:
    """Forced-choice consistency per respondent.

    ``share[r]`` is the share of respondent r's answered videos that pass ``rule``; respondents
    below ``min_share`` (or with fewer than ``min_videos`` answered videos) are flagged.
    """

    rule: str
    min_share: float
    min_videos: int
    answered: np.ndarray  # (R,) int
    share: np.ndarray  # (R,) float, NaN where nothing was answered
    flagged: np.ndarray  # (R,) bool


def screen_respondents(
    responses: Responses, rule: str = "word_in_top", min_share: float = 0.5, min_videos: int = 1
) -> Screening:
    """Check each respondent's forced-choice words against their ratings.

    Rules: ``word_in_top`` — the word's scale got the respondent's highest rating of that video
    (ties count); ``word_is_unique_top`` — and no other scale got as much; ``word_is_intended`` —
    the word is the intended emotion. Videos without a word or without all ratings are skipped.
    """
    if rule not in SCREEN_RULES:
        raise EvaluationError(f"unknown screening rule {rule!r} (rules: {', '.join(SCREEN_RULES)})")
    d = responses.design
    rat, words = responses.ratings, responses.words
    usable = (words != MISSING) & (rat != MISSING).all(axis=2)
    w = np.where(words == MISSING, 0, words)
    word_rating = np.take_along_axis(rat, w[..., None], axis=2)[..., 0]
    top = rat.max(axis=2)
    if rule == "word_in_top":
        ok = word_rating == top
    elif rule == "word_is_unique_top":
        ok = (word_rating == top) & ((rat == top[..., None]).sum(axis=2) == 1)
    else:
        intended = np.array([d.emotion_index(s.emotion) for s in d.stimuli])
        ok = words == intended[None, :]
    answered = usable.sum(axis=1)
    passed = (ok & usable).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(answered > 0, passed / np.maximum(answered, 1), np.nan)
    flagged = (answered < min_videos) | ~(share >= min_share)
    return Screening(rule, min_share, min_videos, answered, share, flagged)


def _delta(values: np.ndarray, n_c: np.ndarray, level: str) -> np.ndarray:
    c = values[:, None]
    k = values[None, :]
    if level == "nominal":
        return (c != k).astype(float)
    if level == "interval":
        return (c - k) ** 2
    if level == "ordinal":
        cum = np.cumsum(n_c)
        lo = np.minimum(np.arange(len(values))[:, None], np.arange(len(values))[None, :])
        hi = np.maximum(np.arange(len(values))[:, None], np.arange(len(values))[None, :])
        between = cum[hi] - np.where(lo > 0, cum[np.maximum(lo - 1, 0)], 0.0)
        return (between - (n_c[lo] + n_c[hi]) / 2.0) ** 2
    raise EvaluationError(f"unknown level of measurement {level!r}")


def krippendorff_alpha(
    data: np.ndarray, level: str = "ordinal", values: np.ndarray | None = None
) -> float:
    """Krippendorff's alpha from a raters × units matrix (NaN = missing).

    Coincidence-matrix form (Krippendorff 2011): ``α = 1 − (n − 1) · Σ o_ck δ_ck / Σ n_c n_k δ_ck``
    over pairable units (two or more values).

    Parameters
    ----------
    data : (raters, units) float
    level : {"nominal", "ordinal", "interval"}
    values : (V,) float, optional
        The value domain (default: the values present).
    """
    data = np.asarray(data, dtype=np.float64)
    present = ~np.isnan(data)
    if values is None:
        values = np.unique(data[present])
    values = np.asarray(values, dtype=np.float64)
    idx = np.searchsorted(values, np.where(present, data, values[0]))
    # per unit, counts of each value: (units, V)
    n_uv = np.zeros((data.shape[1], len(values)))
    units = np.broadcast_to(np.arange(data.shape[1]), data.shape)
    np.add.at(n_uv, (units[present], idx[present]), 1.0)
    m = n_uv.sum(axis=1)
    pair = m >= 2
    n_uv, m = n_uv[pair], m[pair]
    if not len(m):
        return float("nan")
    w = 1.0 / (m - 1.0)
    o = np.einsum("uc,uk,u->ck", n_uv, n_uv, w) - np.diag(np.einsum("uc,u->c", n_uv, w))
    n_c = o.sum(axis=1)
    n = n_c.sum()
    delta = _delta(values, n_c, level)
    d_o = (o * delta).sum()
    d_e = (np.outer(n_c, n_c) * delta).sum()
    if d_e == 0:
        return float("nan")
    return float(1.0 - (n - 1.0) * d_o / d_e)


def _reliability_data(responses: Responses, target_only: bool = False) -> np.ndarray:
    rat = responses.ratings.astype(np.float64)
    rat[responses.ratings == MISSING] = np.nan
    if target_only:
        d = responses.design
        e = np.array([d.emotion_index(s.emotion) for s in d.stimuli])
        rat = rat[:, np.arange(len(e)), e]  # (R, S): the intended emotion's scale only
    return rat.reshape(len(responses.respondents), -1)


def alpha_report(responses: Responses, level: str = "ordinal") -> dict:
    """Krippendorff's alpha over the (video, scale) units, on target scales only, and each
    respondent's leave-one-out change ``Δα = α_without − α`` (positive: the respondent lowers
    agreement)."""
    data = _reliability_data(responses)
    values = np.array(responses.design.levels, dtype=np.float64)
    overall = krippendorff_alpha(data, level, values)
    target = krippendorff_alpha(_reliability_data(responses, True), level, values)
    keep = np.ones(len(data), dtype=bool)
    loo = np.empty(len(data))
    for i in range(len(data)):  # one vectorised alpha per respondent left out
        keep[i] = False
        loo[i] = krippendorff_alpha(data[keep], level, values)
        keep[i] = True
    return {
        "level": level,
        "alpha": overall,
        "alpha_target_scales": target,
        "loo_alpha": loo,
        "loo_delta": loo - overall,
    }


def tost_welch(a: np.ndarray, b: np.ndarray, margin: float) -> tuple[float, float, float]:
    """Two one-sided Welch t-tests of ``|mean(a) − mean(b)| < margin``.

    Returns
    -------
    p, p_lower, p_upper : float
        ``p = max(p_lower, p_upper)``; equivalence at level α when ``p < α``.
    """
    lower = sps.ttest_ind(np.asarray(a) + margin, b, equal_var=False, alternative="greater")
    upper = sps.ttest_ind(np.asarray(a) - margin, b, equal_var=False, alternative="less")
    return max(lower.pvalue, upper.pvalue), float(lower.pvalue), float(upper.pvalue)


def complete_vs_incomplete(responses: Responses, margin: float = 0.5) -> list[dict]:
    """Per rated dimension, complete vs incomplete respondents.

    - the paper's one-way ANOVA on the pooled ratings (ratings treated as independent);
    - per-respondent mean ratings (one value per respondent, respecting repeated measures):
      Welch's t-test and the Mann–Whitney U test;
    - TOST equivalence of the per-respondent means within ±``margin`` rating points.

    Entries are NaN where a group has fewer than two respondents.
    """
    d = responses.design
    rat = responses.ratings
    out = []
    comp = responses.complete
    for ei, emo in enumerate(d.emotions):
        col = rat[:, :, ei]
        given = col != MISSING
        pooled_c = col[comp][given[comp]].astype(float)
        pooled_i = col[~comp][given[~comp]].astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            means = np.where(
                given.any(axis=1), (col * given).sum(axis=1) / given.sum(axis=1), np.nan
            )
        mc = means[comp & ~np.isnan(means)]
        mi = means[~comp & ~np.isnan(means)]
        row = {
            "scale": emo.name,
            "n_complete": len(mc),
            "n_incomplete": len(mi),
            "ratings_complete": len(pooled_c),
            "ratings_incomplete": len(pooled_i),
            "mean_complete": float(np.mean(mc)) if len(mc) else float("nan"),
            "mean_incomplete": float(np.mean(mi)) if len(mi) else float("nan"),
            "anova_F": float("nan"),
            "anova_p": float("nan"),
            "welch_t": float("nan"),
            "welch_p": float("nan"),
            "mannwhitney_U": float("nan"),
            "mannwhitney_p": float("nan"),
            "tost_margin": margin,
            "tost_p": float("nan"),
        }
        if len(pooled_c) >= 2 and len(pooled_i) >= 2:
            f = sps.f_oneway(pooled_c, pooled_i)
            row["anova_F"], row["anova_p"] = float(f.statistic), float(f.pvalue)
        if len(mc) >= 2 and len(mi) >= 2:
            t = sps.ttest_ind(mc, mi, equal_var=False)
            u = sps.mannwhitneyu(mc, mi, alternative="two-sided")
            row["welch_t"], row["welch_p"] = float(t.statistic), float(t.pvalue)
            row["mannwhitney_U"], row["mannwhitney_p"] = float(u.statistic), float(u.pvalue)
            row["tost_p"] = float(tost_welch(mc, mi, margin)[0])
        out.append(row)
    return out


@dataclass(frozen=True)
class Bootstrap:
    """Respondent-cluster bootstrap of every J.

    Attributes
    ----------
    estimate : (P, E + 1)
        J per comparison and intended emotion, then the mean over emotions.
    low, high : (P, E + 1)
        Interval bounds at ``confidence``.
    bias : (P, E + 1)
        Mean of the bootstrap distribution minus the estimate (J is biased downward by noise).
    method : str
        ``"bca"``, ``"basic"`` or ``"percentile"``.
    """

    estimate: np.ndarray
    low: np.ndarray
    high: np.ndarray
    bias: np.ndarray
    method: str
    confidence: float
    n_resamples: int
    seed: int | None


def _stat(design, counts: np.ndarray) -> np.ndarray:
    """(..., P, E + 1) J per comparison, per emotion and their mean, from (..., T, E, E, L)."""
    normalised, totals = normalise(counts, design.types.index(design.normalise_to))
    j = compare(design, normalised, ideal_tables(totals, counts.shape[-1]))
    return np.concatenate([j, np.nanmean(j, axis=-1, keepdims=True)], axis=-1)


def bootstrap_jaccard(
    responses: Responses,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    method: str = "bca",
    rng: np.random.Generator | None = None,
    seed: int | None = 0,
    batch: int = 250,
) -> Bootstrap:
    """Bootstrap intervals for every J by resampling respondents with replacement.

    Each resample draws R respondents, sums their counts, normalises, and recomputes every J
    (vectorised over a batch of resamples). BCa uses the leave-one-respondent-out jackknife for
    the acceleration. Reproducible: pass ``rng`` or ``seed``.
    """
    if method not in ("bca", "basic", "percentile"):
        raise EvaluationError(f"unknown interval method {method!r}")
    rng = rng if rng is not None else np.random.default_rng(seed)
    design = responses.design
    per = respondent_counts(responses).astype(np.float64)
    n_r = per.shape[0]
    flat = per.reshape(n_r, -1)
    theta = _stat(design, per.sum(axis=0))
    boots = []
    for start in range(0, n_resamples, batch):
        b = min(batch, n_resamples - start)
        draws = rng.integers(0, n_r, size=(b, n_r))
        weights = np.zeros((b, n_r))
        np.add.at(weights, (np.repeat(np.arange(b), n_r), draws.ravel()), 1.0)
        boots.append(_stat(design, (weights @ flat).reshape(b, *per.shape[1:])))
    dist = np.concatenate(boots)  # (B, P, E + 1)
    alpha = (1.0 - confidence) / 2.0
    with np.errstate(invalid="ignore"):
        if method == "percentile":
            low, high = np.nanquantile(dist, [alpha, 1 - alpha], axis=0)
        elif method == "basic":
            q_lo, q_hi = np.nanquantile(dist, [alpha, 1 - alpha], axis=0)
            low, high = 2 * theta - q_hi, 2 * theta - q_lo
        else:
            prop = (np.sum(dist < theta, axis=0) + 0.5 * np.sum(dist == theta, axis=0)) / len(dist)
            z0 = sps.norm.ppf(np.clip(prop, 1e-12, 1 - 1e-12))
            jack = _stat(design, per.sum(axis=0)[None] - per)  # (R, P, E + 1)
            diff = np.nanmean(jack, axis=0) - jack
            num = np.nansum(diff**3, axis=0)
            den = 6.0 * np.nansum(diff**2, axis=0) ** 1.5
            a = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
            z = sps.norm.ppf([alpha, 1 - alpha])
            lo_p = sps.norm.cdf(z0 + (z0 + z[0]) / (1 - a * (z0 + z[0])))
            hi_p = sps.norm.cdf(z0 + (z0 + z[1]) / (1 - a * (z0 + z[1])))
            flat_d = dist.reshape(len(dist), -1)
            low = np.array(
                [np.nanquantile(flat_d[:, i], p) for i, p in enumerate(lo_p.ravel())]
            ).reshape(theta.shape)
            high = np.array(
                [np.nanquantile(flat_d[:, i], p) for i, p in enumerate(hi_p.ravel())]
            ).reshape(theta.shape)
    bias = np.nanmean(dist, axis=0) - theta
    return Bootstrap(theta, low, high, bias, method, confidence, n_resamples, seed)
