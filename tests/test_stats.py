"""The Appendix D statistics recover known answers from synthetic data."""

import warnings

import numpy as np
import pytest
from scipy.special import expit

from bugjax._src.report import stats


def test_bootstrap_identical_samples_are_similar():
    rng = np.random.default_rng(1)
    a = rng.lognormal(1.0, 0.5, 200)
    p = stats.bootstrap_pvalue(a, a.copy(), seed=3)
    assert p == 1.0  # every resampled difference is at least as extreme as 0


def test_bootstrap_shifted_samples_are_different_and_same_draws_similar():
    rng = np.random.default_rng(2)
    base = rng.normal(2.5, 1.0, 200)
    shifted = rng.normal(3.0, 1.0, 200)  # half a standard deviation: 3.5 standard errors
    same = rng.normal(2.5, 1.0, 200)
    similar, p = stats.bootstrap_similarity({"a": base, "b": shifted, "c": same}, seed=0)
    assert similar.loc["a", "b"] == 0 and p.loc["a", "b"] < 0.01
    assert similar.loc["a", "c"] == 1 and p.loc["a", "c"] > 0.05
    assert (np.diag(similar.to_numpy()) == 1).all()
    assert (similar.to_numpy() == similar.to_numpy().T).all()


def test_bootstrap_success_rates_60_vs_90_percent_differ_but_89_vs_91_do_not():
    rng = np.random.default_rng(4)
    com = rng.random(200) < 0.60
    com1 = rng.random(200) < 0.90
    similar, _ = stats.bootstrap_similarity({"com": com, "com1": com1}, seed=0)
    assert similar.loc["com", "com1"] == 0
    a = np.r_[np.ones(178), np.zeros(22)]  # 89 %
    b = np.r_[np.ones(182), np.zeros(18)]  # 91 %
    similar, p = stats.bootstrap_similarity({"a": a, "b": b}, seed=0)
    assert similar.loc["a", "b"] == 1 and p.loc["a", "b"] > 0.3


def test_bootstrap_pairs_in_processes_give_the_one_process_matrix(monkeypatch):
    """Pairs sent to worker processes draw from their own seeds: the same p-values as in one process."""
    rng = np.random.default_rng(3)
    samples = {k: rng.normal(m, 1.0, 150) for k, m in zip("abcd", (0.0, 0.1, 0.3, 0.0))}
    one = stats.bootstrap_similarity(samples, n_resamples=2000, seed=4, workers=1)[1]
    monkeypatch.setattr(stats, "PARALLEL_DRAWS", 0)
    many = stats.bootstrap_similarity(samples, n_resamples=2000, seed=4, workers=2)[1]
    assert np.array_equal(one.to_numpy(), many.to_numpy())
    assert len(np.unique(one.to_numpy()[np.triu_indices(4, 1)])) > 1  # the pairs did differ


def test_bootstrap_pvalue_is_calibrated_under_the_null():
    """Under H0 the test rejects at about its level alpha (here over 300 null pairs)."""
    rng = np.random.default_rng(5)
    rejections = [
        stats.bootstrap_pvalue(rng.exponential(1.0, 50), rng.exponential(1.0, 50), n_resamples=400, seed=k) < 0.05
        for k in range(300)
    ]
    assert 0.01 < np.mean(rejections) < 0.10


def test_bootstrap_is_seeded_and_drops_nonfinite():
    rng = np.random.default_rng(6)
    a, b = rng.normal(0, 1, 100), rng.normal(0.25, 1, 100)
    p1 = stats.bootstrap_pvalue(a, b, seed=11)
    assert stats.bootstrap_pvalue(a, b, seed=11) == p1
    assert stats.bootstrap_pvalue(np.r_[a, np.nan, np.inf], b, seed=11) == p1


def test_linear_regression_recovers_slope_and_r2():
    rng = np.random.default_rng(7)
    x = np.repeat([0.0, 0.05, 0.10, 0.15, 0.20], 400)
    y = 2.7 + 12.0 * x + rng.normal(0, 0.5, x.size)
    fit = stats.linear_regression(x, y)
    se = 0.5 / (np.std(x) * np.sqrt(x.size))  # the slope's theoretical standard error
    assert fit.slope == pytest.approx(12.0, abs=4 * se)
    assert (fit.ci_high - fit.ci_low) / 2 == pytest.approx(1.96 * se, rel=0.1)
    assert fit.intercept == pytest.approx(2.7, abs=0.08)  # 4 standard errors
    expected_r2 = 12.0**2 * np.var(x) / (12.0**2 * np.var(x) + 0.25)
    assert fit.r2 == pytest.approx(expected_r2, abs=0.05)
    assert fit.p_value < 1e-10


def test_logistic_regression_recovers_known_slope():
    rng = np.random.default_rng(8)
    x = np.repeat([0.0, 0.05, 0.10, 0.15, 0.20], 4000)
    true_b0, true_b1 = 2.0, -10.0
    y = rng.random(x.size) < expit(true_b0 + true_b1 * x)
    fit = stats.logistic_regression(x, y)
    se = (fit.ci_high - fit.ci_low) / (2 * 1.96)
    assert abs(fit.slope - true_b1) < 3 * se and se < 0.6
    assert fit.intercept == pytest.approx(true_b0, abs=0.15)
    assert fit.p0 == pytest.approx(expit(true_b0), abs=0.02)
    # average marginal effect = mean of b1 * p (1 - p) over the design
    p = expit(true_b0 + true_b1 * x)
    assert fit.ame == pytest.approx(np.mean(true_b1 * p * (1 - p)), abs=0.15)
    assert 0.0 < fit.r2 < 0.5 and fit.p_value < 1e-10


def test_logistic_regression_without_effect_has_tiny_pseudo_r2():
    rng = np.random.default_rng(9)
    x = np.repeat([0.0, 0.2, 0.4, 0.6, 0.8, 1.0], 300)
    y = rng.random(x.size) < 0.9
    fit = stats.logistic_regression(x, y)
    assert fit.r2 < 0.01 and fit.p_value > 0.001 and fit.ci_low < 0 < fit.ci_high


def test_logistic_regression_of_constant_outcome_is_reported_not_fitted():
    x = np.repeat([0.0, 0.1, 0.2], 50)
    fit = stats.logistic_regression(x, np.zeros_like(x))
    assert np.isnan(fit.slope) and "failed" in fit.note
    separated = stats.logistic_regression(x, x < 0.05)
    assert np.isnan(separated.slope) and "no finite fit" in separated.note


def test_a_length_that_never_changes_fits_flat_without_a_warning():
    """Every episode of the same length: the fit is exact (slope 0, the intercept that length), its
    undefined R2 and p-value are NaN with a note, and no numpy warning reaches the user's screen."""
    x = np.repeat([0.0, 0.05, 0.1], 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = stats.linear_regression(x, np.full(x.shape, 1.25))
    assert abs(fit.slope) < 1e-9 and abs(fit.intercept - 1.25) < 1e-9
    assert np.isnan(fit.r2) and np.isnan(fit.p_value) and fit.note
