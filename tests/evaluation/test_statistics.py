"""Statistics against reference implementations (scipy, statsmodels, the krippendorff package)."""

import krippendorff
import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps
from statsmodels.formula.api import ols
from statsmodels.stats.anova import anova_lm
from statsmodels.stats.weightstats import ttost_ind

from facecast.errors import EvaluationError
from facecast.evaluation.responses import MISSING, Responses
from facecast.evaluation.stats import (
    bootstrap_jaccard,
    complete_vs_incomplete,
    krippendorff_alpha,
    screen_respondents,
    tost_welch,
)
from facecast.evaluation.tables import build_tables, compare, normalise, respondent_counts


@pytest.mark.parametrize("level", ["nominal", "ordinal", "interval"])
def test_krippendorff_alpha_matches_the_reference_package(level):
    rng = np.random.default_rng(5)
    truth = rng.integers(0, 6, 60)
    data = np.clip(truth + rng.integers(-1, 2, (9, 60)), 0, 5).astype(float)
    data[rng.random(data.shape) < 0.3] = np.nan
    ours = krippendorff_alpha(data, level, np.arange(6.0))
    ref = krippendorff.alpha(
        reliability_data=data, level_of_measurement=level, value_domain=np.arange(6)
    )
    assert ours == pytest.approx(ref, abs=1e-10)
    assert 0.2 < ours < 1.0


def test_krippendorff_alpha_on_a_study(study):
    rat = study.ratings.astype(float).reshape(len(study.respondents), -1)
    rat[rat == MISSING] = np.nan
    ref = krippendorff.alpha(
        reliability_data=rat, level_of_measurement="ordinal", value_domain=np.arange(6)
    )
    assert krippendorff_alpha(rat, "ordinal", np.arange(6.0)) == pytest.approx(ref, abs=1e-10)


def test_complete_vs_incomplete_against_references(study):
    rows = complete_vs_incomplete(study, margin=0.5)
    assert [r["scale"] for r in rows] == list(study.design.emotion_names)
    for e, row in enumerate(rows):
        col = study.ratings[:, :, e]
        given = col != MISSING
        # the paper's ANOVA on pooled ratings, via statsmodels OLS
        y = np.concatenate([col[i][given[i]] for i in range(len(col))]).astype(float)
        g = np.concatenate(
            [[int(study.complete[i])] * int(given[i].sum()) for i in range(len(col))]
        )
        table = anova_lm(ols("y ~ C(g)", data=pd.DataFrame({"y": y, "g": g})).fit())
        assert row["anova_F"] == pytest.approx(table["F"].iloc[0], rel=1e-9)
        assert row["anova_p"] == pytest.approx(table["PR(>F)"].iloc[0], rel=1e-9)
        # per-respondent means, computed here independently
        means = np.array([col[i][given[i]].mean() for i in range(len(col)) if given[i].any()])
        comp = np.array([study.complete[i] for i in range(len(col)) if given[i].any()])
        a, b = means[comp], means[~comp]
        assert row["welch_p"] == pytest.approx(
            sps.ttest_ind(a, b, equal_var=False).pvalue, rel=1e-9
        )
        assert row["mannwhitney_p"] == pytest.approx(sps.mannwhitneyu(a, b).pvalue, rel=1e-9)
        p_ref = ttost_ind(a, b, -0.5, 0.5, usevar="unequal")[0]
        assert row["tost_p"] == pytest.approx(p_ref, rel=1e-7)


def test_tost_welch_matches_statsmodels():
    rng = np.random.default_rng(2)
    a, b = rng.normal(1.0, 1.0, 40), rng.normal(1.2, 1.5, 25)
    for margin in (0.1, 0.5, 1.0):
        p, p_lo, p_hi = tost_welch(a, b, margin)
        ref = ttost_ind(a, b, -margin, margin, usevar="unequal")
        assert p == pytest.approx(ref[0], rel=1e-9)
        assert p_lo == pytest.approx(ref[1][1], rel=1e-9) and p_hi == pytest.approx(
            ref[2][1], rel=1e-9
        )


def test_screening_rules(small_design):
    ratings = np.array(
        [
            [[5, 0], [0, 4], [3, 3], [1, 2]],  # words: HAP ok, ANG ok, HAP tie, ANG ok
            [[0, 5], [5, 0], [1, 0], [0, 1]],  # every word contradicts the ratings
        ]
    )
    words = np.array([[0, 1, 0, 1], [0, 1, 1, 0]])
    r = Responses(small_design, ("a", "b"), [True, True], ratings, words)
    top = screen_respondents(r, "word_in_top")
    np.testing.assert_allclose(top.share, [1.0, 0.0])
    assert top.flagged.tolist() == [False, True]
    unique = screen_respondents(r, "word_is_unique_top")
    assert unique.share[0] == pytest.approx(0.75)
    intended = screen_respondents(r, "word_is_intended")
    np.testing.assert_allclose(intended.share, [1.0, 0.5])
    with pytest.raises(EvaluationError, match="unknown screening rule"):
        screen_respondents(r, "vibes")


def test_simulated_careless_respondents_are_flagged(design):
    from facecast.evaluation.simulate import simulate_study

    r = simulate_study(design, np.random.default_rng(4), respondents=60, complete=60, careless=3)
    flagged = screen_respondents(r).flagged
    assert 3 <= flagged.sum() <= 5


def test_bootstrap_is_reproducible_and_brackets_the_estimate(study):
    a = bootstrap_jaccard(study, 300, seed=42)
    b = bootstrap_jaccard(study, 300, seed=42)
    c = bootstrap_jaccard(study, 300, seed=43)
    np.testing.assert_array_equal(a.low, b.low)
    np.testing.assert_array_equal(a.high, b.high)
    assert not np.array_equal(a.low, c.low)
    tables = build_tables(study)
    j = compare(study.design, tables.normalised, tables.ideal)
    np.testing.assert_allclose(a.estimate[:, :-1], j)
    np.testing.assert_allclose(a.estimate[:, -1], j.mean(axis=1))
    assert (a.low <= a.high).all()
    assert (a.bias[3, :-1] < 0).all()  # J between two estimated tables is biased downward


@pytest.mark.parametrize(
    ("ours", "scipy_method"), [("percentile", "percentile"), ("basic", "basic"), ("bca", "BCa")]
)
def test_bootstrap_intervals_agree_with_scipy(study, ours, scipy_method):
    design = study.design
    per = respondent_counts(study).astype(float)
    ref_type = design.types.index(design.normalise_to)

    def mean_j(idx, axis=-1):
        from facecast.evaluation.tables import ideal_tables

        norm, totals = normalise(per[np.asarray(idx, dtype=int)].sum(axis=0), ref_type)
        return compare(design, norm, ideal_tables(totals, 6))[3].mean()  # live vs rendered

    res = sps.bootstrap(
        (np.arange(len(study.respondents)),), mean_j, n_resamples=3000, vectorized=False,
        method=scipy_method, rng=np.random.default_rng(1),
    )  # fmt: skip
    mine = bootstrap_jaccard(study, 3000, method=ours, seed=1)
    assert mine.low[3, -1] == pytest.approx(res.confidence_interval.low, abs=0.006)
    assert mine.high[3, -1] == pytest.approx(res.confidence_interval.high, abs=0.006)
