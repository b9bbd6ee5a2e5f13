"""Extreme-value statistics of the traffic runs (#19): block maxima, fits and return levels
against closed forms and scipy.stats on synthetic maxima of known distributions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from vbi.traffic.extremes import assessment_daf, block_maxima, fit_maxima, return_level


def test_block_maxima_are_the_largest_value_of_each_block():
    values = np.array([1.0, 5.0, 2.0, np.nan, 7.0, 3.0, 9.0])
    blocks = np.array([0, 0, 1, 1, 3, 3, 9])  # block 2 empty, block 9 outside
    out = block_maxima(values, blocks, 4)
    np.testing.assert_array_equal(out[[0, 1, 3]], [5.0, 2.0, 7.0])
    assert np.isnan(out[2])


def test_gumbel_return_level_is_the_closed_form_of_the_fitted_parameters():
    rng = np.random.default_rng(1)
    x = stats.gumbel_r.rvs(loc=100.0, scale=8.0, size=4000, random_state=rng)
    fit = fit_maxima(x, "gumbel")
    loc, scale = stats.gumbel_r.fit(x)
    assert fit.params == pytest.approx((loc, scale), rel=1e-12)
    R, n = 1000.0, 250.0
    p = 1 / (R * n)
    closed = loc - scale * np.log(-np.log(1 - p))  # Gumbel quantile
    assert return_level(fit, R, n) == pytest.approx(closed, rel=1e-12)
    true = 100.0 - 8.0 * np.log(-np.log(1 - p))
    # within sampling error of the true return level: the maximum-likelihood variance of a
    # Gumbel quantile, beta^2/n (1.1087 + 0.5140 y + 0.6079 y^2), y the reduced variate
    y = -np.log(-np.log(1 - p))
    se = 8.0 * np.sqrt((1.1087 + 0.5140 * y + 0.6079 * y**2) / len(x))
    assert abs(return_level(fit, R, n) - true) < 4 * se


def test_gev_fit_recovers_a_known_distribution():
    rng = np.random.default_rng(2)
    c, loc, scale = 0.1, 50.0, 5.0  # scipy's sign: a bounded upper tail
    x = stats.genextreme.rvs(c, loc=loc, scale=scale, size=5000, random_state=rng)
    fit = fit_maxima(x, "gev")
    assert fit.params[0] == pytest.approx(c, abs=0.03)
    assert fit.params[1] == pytest.approx(loc, rel=0.01)
    assert fit.params[2] == pytest.approx(scale, rel=0.04)
    q = 1 - 1 / (100 * 250)
    assert return_level(fit, 100, 250) == pytest.approx(
        stats.genextreme.ppf(q, *fit.params), rel=1e-12
    )
    assert return_level(fit, 100, 250) == pytest.approx(
        stats.genextreme.ppf(q, c, loc=loc, scale=scale), rel=0.03
    )


def test_assessment_daf_of_a_scaled_series_is_the_scale_exactly():
    rng = np.random.default_rng(3)
    static = stats.gumbel_r.rvs(loc=2.0e6, scale=1.5e5, size=300, random_state=rng)
    out = assessment_daf(static, 1.07 * static, "gumbel", 1000, 250, bootstrap=50, seed=4)
    # the maximum-likelihood fit is scale-equivariant: every resample gives 1.07
    assert out["assessment_daf"] == pytest.approx(1.07, rel=1e-6)
    assert out["ci"] == pytest.approx([1.07, 1.07], rel=1e-6)
    assert out["characteristic_static"] == pytest.approx(
        return_level(fit_maxima(static), 1000, 250), rel=1e-12
    )


def test_assessment_daf_interval_covers_a_known_ratio():
    rng = np.random.default_rng(5)
    n = 400
    static = stats.gumbel_r.rvs(loc=100.0, scale=10.0, size=n, random_state=rng)
    dynamic = static * (1.05 + 0.02 * rng.standard_normal(n))
    out = assessment_daf(static, dynamic, "gumbel", 100, 250, bootstrap=300, seed=6)
    lo, hi = out["ci"]
    assert lo < out["assessment_daf"] < hi
    assert lo < 1.05 < hi + 0.01
    assert out["bootstrap"] == 300


def test_a_point_mass_has_its_value_as_return_level():
    with pytest.raises(ValueError, match="too few"):
        fit_maxima(np.full(2, 3.5e6))
    fit = fit_maxima(np.full(10, 3.5e6))
    assert fit.distribution == "point"
    assert return_level(fit, 1000, 250) == 3.5e6
