import numpy as np
import pytest

from harness.reports.stats import (
    bootstrap_mean_ci,
    difference_ci,
    mean_interval,
    moving_average,
    probability_of_improvement,
    probability_of_improvement_ci,
)


def test_bootstrap_of_a_constant_is_the_constant():
    mean, low, high = bootstrap_mean_ci(np.full((5, 3), 0.7), np.random.default_rng(0))
    np.testing.assert_allclose([mean, low, high], np.full((3, 3), 0.7))


def test_bootstrap_interval_matches_the_normal_approximation():
    # Known answer: for n iid N(mu, sigma^2) samples, the 95% interval of the mean is
    # close to mu_hat +- 1.96 sigma_hat / sqrt(n).
    rng = np.random.default_rng(1)
    values = rng.normal(3.0, 2.0, size=400)
    interval = mean_interval(values, np.random.default_rng(2))
    half_width = 1.96 * values.std(ddof=1) / np.sqrt(len(values))
    assert interval.estimate == pytest.approx(values.mean())
    assert interval.high - interval.estimate == pytest.approx(half_width, rel=0.15)
    assert interval.estimate - interval.low == pytest.approx(half_width, rel=0.15)


def test_bootstrap_ignores_missing_seeds_per_point():
    values = np.array([[1.0, 2.0], [3.0, np.nan]])
    mean, _, _ = bootstrap_mean_ci(values, np.random.default_rng(0))
    np.testing.assert_allclose(mean, [2.0, 2.0])


def test_probability_of_improvement():
    assert probability_of_improvement(np.array([3, 4]), np.array([1, 2])) == 1.0
    assert probability_of_improvement(np.array([1, 2]), np.array([1, 2])) == 0.5
    assert probability_of_improvement(np.array([1.0]), np.array([0.0, 2.0])) == 0.5
    separated = probability_of_improvement_ci(np.array([5.0, 6, 7]), np.array([1.0, 2, 3]), np.random.default_rng(0))
    assert (separated.estimate, separated.low, separated.high) == (1.0, 1.0, 1.0)
    overlap = probability_of_improvement_ci(np.array([1.0, 3, 5]), np.array([2.0, 4, 6]), np.random.default_rng(0))
    assert overlap.low < overlap.estimate < overlap.high
    diff = difference_ci(np.array([2.0, 2.0]), np.array([1.0, 1.0]), np.random.default_rng(0))
    assert (diff.estimate, diff.low, diff.high) == (1.0, 1.0, 1.0)


def test_moving_average():
    np.testing.assert_allclose(moving_average(np.array([1.0, 2, 3, 4]), 2), [1.0, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(moving_average(np.array([1.0, 2, 3]), 1), [1.0, 2, 3])
