"""The paper's Table 2 (happiness) and Table 3, reproduced exactly (evaluation-method.md §6)."""

import numpy as np
import pytest
from scipy.spatial.distance import braycurtis

from facecast.evaluation.tables import ideal_tables, jaccard, summary

# Table 2, rows Hap, Ang, Dis, Sur, Fea, Sad; columns levels 0..5.
REFERENCE = np.array(
    [
        [0, 0, 1, 4, 12, 33],
        [45, 5, 0, 0, 0, 0],
        [46, 4, 0, 0, 0, 0],
        [40, 6, 2, 2, 0, 0],
        [45, 4, 0, 1, 0, 0],
        [43, 5, 1, 1, 0, 0],
    ],
    dtype=float,
)
LIVE = np.array(
    [
        [0.00, 0.63, 2.22, 7.91, 15.82, 23.42],
        [47.78, 2.22, 0.00, 0.00, 0.00, 0.00],
        [47.15, 2.85, 0.00, 0.00, 0.00, 0.00],
        [36.71, 8.54, 3.48, 1.27, 0.00, 0.00],
        [48.10, 1.90, 0.00, 0.00, 0.00, 0.00],
        [45.25, 3.48, 0.32, 0.95, 0.00, 0.00],
    ]
)
RENDERED = np.array(
    [
        [8.72, 2.33, 5.52, 10.17, 12.21, 11.05],
        [38.95, 4.36, 1.74, 1.45, 1.45, 2.03],
        [42.73, 4.36, 1.45, 1.16, 0.29, 0.00],
        [41.28, 6.98, 0.58, 0.58, 0.58, 0.00],
        [41.86, 4.07, 0.87, 1.74, 0.00, 1.45],
        [45.06, 2.91, 1.45, 0.29, 0.29, 0.00],
    ]
)
TABLE3 = {
    "ideal vs reference": ([0.724, 0.769, 0.438, 0.661, 0.560, 0.781], 0.656, 0.122),
    "ideal vs live": ([0.707, 0.475, 0.599, 0.540, 0.445, 0.449], 0.536, 0.094),
    "ideal vs rendered": ([0.583, 0.533, 0.459, 0.480, 0.380, 0.387], 0.470, 0.073),
    "live vs rendered": ([0.754, 0.784, 0.738, 0.842, 0.834, 0.793], 0.791, 0.038),
}


def ideal_happiness():
    totals = np.full((6, 6), 50.0)
    return ideal_tables(totals, 6)[0]


def test_ideal_table_for_happiness():
    ideal = ideal_happiness()
    np.testing.assert_array_equal(ideal[0], [0, 0, 0, 0, 0, 50])
    np.testing.assert_array_equal(ideal[1:, 0], 50)
    assert ideal.sum() == 300


def test_table2_happiness_column_of_table3():
    ideal = ideal_happiness()
    got = {
        "ideal vs reference": jaccard(ideal, REFERENCE),
        "ideal vs live": jaccard(ideal, LIVE),
        "ideal vs rendered": jaccard(ideal, RENDERED),
        "live vs rendered": jaccard(LIVE, RENDERED),
    }
    assert got["ideal vs reference"] == pytest.approx(252 / 348, abs=1e-12)
    for name, value in got.items():
        assert round(float(value), 3) == TABLE3[name][0][0], name
    assert got["ideal vs live"] == pytest.approx(0.706533, abs=1e-6)
    assert got["ideal vs rendered"] == pytest.approx(0.582883, abs=1e-6)
    assert got["live vs rendered"] == pytest.approx(0.754269, abs=1e-6)
    assert jaccard(REFERENCE, LIVE) == pytest.approx(0.858276, abs=1e-6)
    assert jaccard(REFERENCE, RENDERED) == pytest.approx(0.761221, abs=1e-6)


def test_bray_curtis_identity_and_serialised_vectors():
    x, y = LIVE.ravel(), RENDERED.ravel()
    bc = braycurtis(x, y)
    assert jaccard(x, y, table_ndim=1) == pytest.approx((1 - bc) / (1 + bc), abs=1e-12)
    assert jaccard(x, y, table_ndim=1) == pytest.approx(jaccard(LIVE, RENDERED), abs=1e-15)
    assert jaccard(LIVE, LIVE) == 1.0
    assert np.isnan(jaccard(np.zeros(4), np.zeros(4)))
    stack = jaccard(np.stack([LIVE, REFERENCE]), RENDERED)
    np.testing.assert_allclose(stack, [jaccard(LIVE, RENDERED), jaccard(REFERENCE, RENDERED)])


def test_table3_means_and_population_std():
    for name, (values, mean, sd) in TABLE3.items():
        m, s = summary(np.array(values))
        # to three decimals (0.6555 is printed 0.656 by the paper: half up)
        assert abs(float(m) - mean) <= 0.0005 + 1e-9, name
        assert abs(float(s) - sd) <= 0.0005 + 1e-9, name
        assert round(float(np.std(values, ddof=1)), 3) != sd  # the paper used ddof = 0
