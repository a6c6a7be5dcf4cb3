import numpy as np
import pytest

from reachbench.reports.stats import (
    bootstrap_mean_ci,
    difference_ci,
    interquartile_mean,
    iqm_interval,
    mean_interval,
    moving_average,
    performance_profile,
    performance_profile_ci,
    probability_of_improvement,
    probability_of_improvement_ci,
    ratio_ci,
    seeded_rng,
    stratified_bootstrap_ci,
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


def test_interquartile_mean_drops_the_lowest_and_highest_quarter():
    assert interquartile_mean(np.array([1.0, 2, 3, 4])) == 2.5  # (2 + 3) / 2
    assert interquartile_mean(np.array([100.0, 1, 3, 2, 4])) == 3.0  # floor(5/4) = 1 cut each side: (2 + 3 + 4) / 3
    assert interquartile_mean(np.array([8.0, 1, 2, 3, 4, 5, 6, 7])) == 4.5  # (3 + 4 + 5 + 6) / 4
    assert interquartile_mean(np.array([0.3, 0.9])) == pytest.approx(0.6)  # too few to trim: the mean
    assert np.isnan(interquartile_mean(np.array([])))


def test_iqm_interval_is_robust_to_one_outlying_seed():
    values = np.array([0.8, 0.8, 0.8, 0.8, 0.0])
    interval = iqm_interval(values, np.random.default_rng(0))
    assert interval.estimate == pytest.approx(0.8)  # the mean would be 0.64
    assert interval.low <= interval.estimate <= interval.high
    constant = iqm_interval(np.full(4, 0.25), np.random.default_rng(0))
    assert (constant.estimate, constant.low, constant.high) == (0.25, 0.25, 0.25)


def test_stratified_bootstrap_keeps_every_task_in_every_resample():
    # Task 0 scores 0 on every run, task 1 scores 10: a resample that kept both tasks always
    # has mean 5; pooling the 6 scores and resampling them would not.
    scores = np.array([[0.0, 10.0], [0.0, 10.0], [0.0, 10.0]])
    interval = stratified_bootstrap_ci(scores, lambda s: float(np.mean(s)), np.random.default_rng(0))
    assert (interval.estimate, interval.low, interval.high) == (5.0, 5.0, 5.0)
    varied = stratified_bootstrap_ci(
        np.array([[0.0, 10.0], [2.0, 10.0], [4.0, 10.0]]), lambda s: float(np.mean(s)), np.random.default_rng(0)
    )
    assert varied.estimate == 6.0 and 5.0 <= varied.low < 6.0 < varied.high <= 7.0


def test_performance_profile_counts_runs_strictly_above_each_level():
    scores = np.array([0.2, 0.5, 0.9, 1.0])
    np.testing.assert_allclose(performance_profile(scores, np.array([0.0, 0.5, 0.95, 1.0])), [1.0, 0.5, 0.25, 0.0])
    profile, low, high = performance_profile_ci(scores, np.array([0.0, 0.5]), np.random.default_rng(0))
    np.testing.assert_allclose(profile, [1.0, 0.5])
    assert low[0] == high[0] == 1.0 and low[1] < 0.5 < high[1]


def test_ratio_of_means_with_its_interval():
    exact = ratio_ci(np.array([2.0, 2.0]), np.array([4.0, 4.0]), np.random.default_rng(0))
    assert (exact.estimate, exact.low, exact.high) == (0.5, 0.5, 0.5)
    spread = ratio_ci(np.array([1.0, 3.0]), np.array([4.0, 4.0]), np.random.default_rng(0))
    assert (spread.estimate, spread.low, spread.high) == (0.5, 0.25, 0.75)  # resampled means 1, 2, 3 over 4
    with pytest.raises(ValueError, match="positive"):
        ratio_ci(np.array([1.0, -1.0]), np.array([4.0, 4.0]), np.random.default_rng(0))


def test_seeded_generators_depend_on_their_key_only():
    assert seeded_rng("claim/C4/0").integers(0, 10**9, 5).tolist() == seeded_rng("claim/C4/0").integers(0, 10**9, 5).tolist()
    assert seeded_rng("claim/C4/0").integers(0, 10**9, 5).tolist() != seeded_rng("claim/C4/1").integers(0, 10**9, 5).tolist()
