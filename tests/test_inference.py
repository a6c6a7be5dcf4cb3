"""Exact tests, intervals, survival estimates and seed counts of `reachbench.reports.inference`,
checked against hand enumerations, closed forms and small simulations."""

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from reachbench.reports.inference import (
    MC_RESAMPLES,
    bca_interval,
    coverage,
    exact_signed_rank,
    holm,
    kaplan_meier,
    logrank,
    minimum_p,
    paired_sign_flip,
    proportion_test,
    restricted_mean,
    restricted_times,
    seeds_for_power,
    t_interval,
    t_power,
    unpaired_permutation,
    welch_interval,
)
from reachbench.reports.stats import Interval, bootstrap_mean_ci


def _sign_flip_by_hand(d, alternative):
    """Share of the 2^n sign patterns whose sum is at least as extreme as the observed one."""
    observed = sum(d)
    sums = [sum(s * abs(v) for s, v in zip(signs, d)) for signs in itertools.product((1, -1), repeat=len(d))]
    hits = [s >= observed - 1e-12 if alternative == "greater" else s <= observed + 1e-12 for s in sums]
    return sum(hits) / len(sums)


# --------------------------------------------------------------------------- sign flip


def test_sign_flip_all_positive_is_the_floor():
    result = paired_sign_flip([1, 2, 3, 4, 5], "greater")
    assert result.p_value == pytest.approx(1 / 32)
    assert result.n == 5
    assert result.method == "exact sign-flip, 32 flips"
    assert result.estimate == pytest.approx(3.0)


def test_sign_flip_mixed_signs_matches_the_enumeration():
    d = [1, -2, 3, 4, 5]
    # sum 11 of magnitudes 15: a flip set with magnitude sum <= 2 ({}, {1}, {2}) is as large
    assert _sign_flip_by_hand(d, "greater") == pytest.approx(3 / 32)
    assert paired_sign_flip(d, "greater").p_value == pytest.approx(3 / 32)
    # 'less': flip sets with magnitude sum >= 2, all but {} and {1}
    assert _sign_flip_by_hand(d, "less") == pytest.approx(30 / 32)
    assert paired_sign_flip(d, "less").p_value == pytest.approx(30 / 32)


def test_sign_flip_real_valued_differences_match_the_enumeration():
    d = [0.3, -1.1, 2.4, 0.9, -0.2, 1.7, 0.05]
    for alternative in ("greater", "less"):
        assert paired_sign_flip(d, alternative).p_value == pytest.approx(_sign_flip_by_hand(d, alternative))


def test_sign_flip_shift_is_non_inferiority():
    # diff > -0.3: the shifted differences 0.8, 0.1, 1.1, 0.4 are all positive
    d = [0.5, -0.2, 0.8, 0.1]
    assert paired_sign_flip(d, "greater", shift=-0.3).p_value == pytest.approx(1 / 16)
    assert paired_sign_flip(d, "greater").p_value == pytest.approx(_sign_flip_by_hand(d, "greater"))
    assert paired_sign_flip(d, "greater").p_value > 1 / 16
    # the estimate and interval stay on the differences themselves, read against the shift
    assert paired_sign_flip(d, "greater", shift=-0.3).estimate == pytest.approx(0.3)


def test_sign_flip_threshold_check_by_shift_or_by_subtracting():
    values, bound = np.array([0.91, 0.95, 0.88, 0.97, 0.93, 0.90]), 0.89
    by_shift = paired_sign_flip(values, "greater", shift=bound)
    by_subtracting = paired_sign_flip(values - bound, "greater")
    assert by_shift.p_value == pytest.approx(by_subtracting.p_value)
    assert by_shift.p_value == pytest.approx(_sign_flip_by_hand(list(values - bound), "greater"))


def test_sign_flip_edge_cases():
    assert paired_sign_flip([0.4] * 6, "greater").p_value == pytest.approx(2.0**-6)
    assert paired_sign_flip([0.4] * 6, "less").p_value == pytest.approx(1.0)
    assert paired_sign_flip([0.0] * 4, "greater").p_value == 1.0
    assert paired_sign_flip([0.0] * 4, "less").p_value == 1.0
    empty = paired_sign_flip([], "greater")
    assert math.isnan(empty.p_value) and empty.n == 0
    # a zero difference flips to itself: same p as without it, but 2x the patterns
    assert paired_sign_flip([1, 2, 0, 3], "greater").p_value == pytest.approx(1 / 8)
    with pytest.raises(ValueError):
        paired_sign_flip([1, 2], "two-sided")


def test_sign_flip_monte_carlo_beyond_16_pairs_is_within_its_error():
    # +-1 differences: the exact p is a binomial tail, 14 of 20 positive -> at most 6 negatives
    d = np.array([1.0] * 14 + [-1.0] * 6)
    exact = sum(math.comb(20, k) for k in range(7)) / 2**20
    result = paired_sign_flip(d, "greater")
    assert result.method == f"Monte-Carlo sign-flip, {MC_RESAMPLES} flips"
    assert abs(result.p_value - exact) < 0.002
    # fixed seed: the same verdict every time
    assert paired_sign_flip(d, "greater").p_value == result.p_value


# --------------------------------------------------------------------------- signed rank


def _signed_rank_by_hand(ranks, positive, alternative):
    observed = sum(r for r, p in zip(ranks, positive) if p)
    sums = [sum(r for r, s in zip(ranks, signs) if s) for signs in itertools.product((True, False), repeat=len(ranks))]
    hits = [s >= observed if alternative == "greater" else s <= observed for s in sums]
    return sum(hits) / len(sums)


def test_signed_rank_hand_case():
    d = [0.5, -1.2, 2.0, 3.1, -4.4, 5.0]  # ranks 1..6, W+ = 1 + 3 + 4 + 6 = 14
    positive = [v > 0 for v in d]
    for alternative in ("greater", "less"):
        expected = _signed_rank_by_hand(range(1, 7), positive, alternative)
        result = exact_signed_rank(d, alternative)
        assert result.p_value == pytest.approx(expected)
        assert result.p_value == pytest.approx(stats.wilcoxon(d, alternative=alternative, method="exact").pvalue)
    assert exact_signed_rank([1, 2, 3, 4, 5], "greater").p_value == pytest.approx(1 / 32)


def test_signed_rank_with_tied_ranks_uses_the_tied_distribution():
    d = [1, 1, 2, 3, -4]  # ranks 1.5, 1.5, 3, 4, 5; W+ = 10
    expected = _signed_rank_by_hand([1.5, 1.5, 3, 4, 5], [True, True, True, True, False], "greater")
    assert expected == pytest.approx(9 / 32)
    assert exact_signed_rank(d, "greater").p_value == pytest.approx(expected)


def test_signed_rank_drops_zeros_and_applies_the_shift():
    assert exact_signed_rank([0, 1, 2, 3], "greater").n == 3
    assert exact_signed_rank([0, 1, 2, 3], "greater").p_value == pytest.approx(1 / 8)
    assert exact_signed_rank([0.5, 0.6, 0.7], "greater", shift=0.5).p_value == pytest.approx(1 / 4)
    assert exact_signed_rank([0, 0], "greater").p_value == 1.0
    assert math.isnan(exact_signed_rank([], "greater").p_value)


# --------------------------------------------------------------------------- unpaired


def test_unpaired_separated_groups_is_one_split_in_twenty():
    result = unpaired_permutation([3, 4, 5], [0, 1, 2], "greater")
    assert result.p_value == pytest.approx(1 / 20)
    assert result.method == "exact permutation, 20 splits"
    assert result.n == (3, 3)
    assert result.estimate == pytest.approx(3.0)
    assert unpaired_permutation([3, 4, 5], [0, 1, 2], "less").p_value == pytest.approx(1.0)


def test_unpaired_shift_matches_the_enumeration():
    x, y, shift = [3, 4, 5], [0, 1, 2], 3.0
    pooled = [v - shift for v in x] + y
    observed = np.mean(np.array(x) - shift) - np.mean(y)
    splits = list(itertools.combinations(range(6), 3))
    diffs = [np.mean([pooled[i] for i in s]) - np.mean([pooled[i] for i in range(6) if i not in s]) for s in splits]
    expected = np.mean([d >= observed - 1e-12 for d in diffs])
    assert unpaired_permutation(x, y, "greater", shift=shift).p_value == pytest.approx(expected)


def test_unpaired_monte_carlo_past_200000_splits():
    # 0/1 values: the exact p is a hypergeometric tail (ones landing in x)
    x = np.array([1.0] * 8 + [0.0] * 3)
    y = np.array([1.0] * 3 + [0.0] * 7)
    assert math.comb(21, 11) > 200_000
    exact = stats.hypergeom(21, 11, 11).sf(7)  # P(at least 8 of the 11 ones in x)
    result = unpaired_permutation(x, y, "greater")
    assert result.method.startswith("Monte-Carlo permutation")
    assert abs(result.p_value - exact) < 0.002


def test_welch_interval_hand_formula():
    x, y = np.array([5.0, 6.0, 8.0, 9.0]), np.array([1.0, 2.0, 2.5])
    vx, vy = x.var(ddof=1) / 4, y.var(ddof=1) / 3
    df = (vx + vy) ** 2 / (vx**2 / 3 + vy**2 / 2)
    half = stats.t.ppf(0.975, df) * math.sqrt(vx + vy)
    interval = welch_interval(x, y)
    diff = x.mean() - y.mean()
    assert (interval.low, interval.high) == pytest.approx((diff - half, diff + half))
    assert unpaired_permutation(x, y, "greater").interval == interval
    assert welch_interval([1, 1], [0, 0]) == Interval(1.0, 1.0, 1.0)


# --------------------------------------------------------------------------- intervals


def test_t_interval_hand_value_and_degenerate_cases():
    interval = t_interval([1, 2, 3, 4, 5])
    half = 2.7764451051977987 * math.sqrt(2.5 / 5)
    assert (interval.estimate, interval.low, interval.high) == pytest.approx((3.0, 3.0 - half, 3.0 + half))
    assert t_interval([2.0, 2.0, 2.0]) == Interval(2.0, 2.0, 2.0)
    rng = np.random.default_rng(4)
    for n, confidence in ((3, 0.95), (8, 0.9), (30, 0.99)):
        sample = rng.normal(2.0, 3.0, size=n)
        ref = stats.ttest_1samp(sample, 0.0).confidence_interval(confidence)
        ours = t_interval(sample, confidence)
        assert (ours.low, ours.high) == pytest.approx((ref.low, ref.high), rel=1e-12)
    single = t_interval([4.0])
    assert single.estimate == 4.0 and math.isnan(single.low) and math.isnan(single.high)
    assert math.isnan(t_interval([]).estimate)


def test_t_interval_covers_at_nominal_by_simulation():
    """t interval coverage at nominal 0.95, 2000 normal samples per n (seed 7):
    n=5: 0.950, n=10: 0.954, n=20: 0.940."""
    rng = np.random.default_rng(7)
    rates = {n: coverage(n, 0.95, 2000, rng) for n in (5, 10, 20)}
    print("t interval coverage:", rates)
    for n, rate in rates.items():
        assert rate >= 0.93, (n, rate)
        assert rate <= 0.97, (n, rate)


@pytest.mark.slow
def test_percentile_bootstrap_covers_too_little_at_five_seeds():
    """The percentile bootstrap of `stats.bootstrap_mean_ci` at n = 5 covers ~0.85 at
    nominal 0.95 (2000 normal samples, seed 11: 0.819, and 0.84 over 12,000 samples; the
    t interval on the same 2000 samples: 0.941). It is z-based and uses the plug-in spread, so it is too narrow by about
    2.78 / (1.96 sqrt(4/5)) = 1.58: the reason the verdicts use exact tests and t intervals."""
    boot_rng = np.random.default_rng(12)

    def percentile(sample):
        mean, low, high = bootstrap_mean_ci(sample, boot_rng, 0.95)
        return Interval(float(mean), float(low), float(high))

    boot = coverage(5, 0.95, 2000, np.random.default_rng(11), interval=percentile)
    t = coverage(5, 0.95, 2000, np.random.default_rng(11))
    print(f"n=5 coverage: percentile bootstrap {boot:.3f}, t interval {t:.3f}")
    assert 0.80 <= boot <= 0.89
    assert t - boot >= 0.05


def test_bca_interval():
    values = np.array([1.0, 2.0, 2.5, 3.0, 4.0, 11.0])
    interval = bca_interval(values, rng=np.random.default_rng(3))
    ref = stats.bootstrap((values,), np.mean, method="BCa", rng=np.random.default_rng(3)).confidence_interval
    assert (interval.low, interval.high) == pytest.approx((ref.low, ref.high))
    assert interval.low < values.mean() < interval.high
    # a right-skewed sample: the interval reaches further up than down
    assert interval.high - values.mean() > values.mean() - interval.low
    assert bca_interval([5.0, 5.0, 5.0]) == Interval(5.0, 5.0, 5.0)
    assert math.isnan(bca_interval([5.0]).low)
    median = bca_interval(values, statistic=np.median, rng=np.random.default_rng(3))
    assert median.estimate == pytest.approx(2.75)
    # a statistic without an axis keyword works too, one resample at a time
    spread = bca_interval(values, statistic=lambda v: float(np.ptp(v)), rng=np.random.default_rng(3), resamples=500)
    assert spread.estimate == pytest.approx(10.0) and spread.low <= 10.0


# --------------------------------------------------------------------------- proportions


def test_proportion_test_exact_binomial_with_a_two_sided_interval():
    result = proportion_test(7, 10, 0.5, "greater")
    assert result.p_value == pytest.approx((120 + 45 + 10 + 1) / 1024)
    assert result.estimate == pytest.approx(0.7)
    # Clopper-Pearson: beta quantiles, two-sided even though the test is one-sided
    assert result.interval.low == pytest.approx(stats.beta.ppf(0.025, 7, 4))
    assert result.interval.high == pytest.approx(stats.beta.ppf(0.975, 8, 3))
    assert proportion_test(2, 10, 0.5, "less").p_value == pytest.approx((1 + 10 + 45) / 1024)
    assert math.isnan(proportion_test(0, 0, 0.5, "greater").p_value)


# --------------------------------------------------------------------------- survival

TIMES, REACHED = [2, 3, 3, 5, 8], [1, 1, 0, 1, 0]


def test_kaplan_meier_hand_values():
    # t=2: 5 at risk, 1 reaches -> 4/5; t=3: 4 at risk (the seed censored at 3 still is),
    # 1 reaches -> 0.8 * 3/4; t=5: 2 at risk, 1 reaches -> 0.6 * 1/2
    event_times, survival = kaplan_meier(TIMES, REACHED)
    np.testing.assert_allclose(event_times, [2, 3, 5])
    np.testing.assert_allclose(survival, [0.8, 0.6, 0.3])
    none_times, none_survival = kaplan_meier([4, 8], [0, 0])
    assert len(none_times) == 0 and len(none_survival) == 0


def test_restricted_mean_hand_values():
    # area: 2 * 1 + 1 * 0.8 + 2 * 0.6 + 3 * 0.3
    # Greenwood: areas after each event 2.9, 2.1, 0.9 -> 2.9^2/(5*4) + 2.1^2/(4*3) + 0.9^2/(2*1)
    interval = restricted_mean(TIMES, REACHED, 8)
    variance = (2.9**2 / 20 + 2.1**2 / 12 + 0.9**2 / 2) * 5 / 4
    half = stats.t.ppf(0.975, 4) * math.sqrt(variance)
    assert (interval.estimate, interval.low, interval.high) == pytest.approx((4.9, 4.9 - half, 4.9 + half))
    # a shorter horizon: 2 * 1 + 1 * 0.8 + 1 * 0.6
    assert restricted_mean(TIMES, REACHED, 4).estimate == pytest.approx(3.4)


def test_restricted_mean_is_the_mean_of_restricted_times_when_censored_at_the_horizon():
    times, reached, horizon = [3, 5, 10, 7, 10, 12, 4], [1, 1, 0, 1, 0, 1, 1], 10
    capped = restricted_times(times, reached, horizon)
    np.testing.assert_allclose(capped, [3, 5, 10, 7, 10, 10, 4])
    km = restricted_mean(times, reached, horizon)
    t = t_interval(capped)
    assert (km.estimate, km.low, km.high) == pytest.approx((t.estimate, t.low, t.high))


def test_restricted_times_refuses_censoring_before_the_horizon():
    with pytest.raises(ValueError):
        restricted_times([3, 5], [1, 0], 8)


def test_logrank():
    same = logrank(TIMES, REACHED, TIMES, REACHED, "greater")
    assert same.p_value == pytest.approx(0.5)
    assert same.estimate == pytest.approx(0.0)
    slow, fast = [20, 30, 33, 50, 80], [2, 3, 3, 5, 8]
    everyone = [1] * 5
    # 'greater': A takes longer to reach the level
    assert logrank(slow, everyone, fast, everyone, "greater").p_value < 0.01
    assert logrank(slow, everyone, fast, everyone, "less").p_value > 0.99
    assert logrank(fast, everyone, slow, everyone, "less").p_value < 0.01
    result = logrank(slow, everyone, fast, everyone, "greater", horizon=8)
    # A reaches nothing by 8: its restricted mean is 8; B's is 2 + 0.8 + 2 * 0.4 + 3 * 0.2
    assert result.estimate == pytest.approx(8 - 4.2)
    assert result.interval.low > 0
    nobody = logrank([8, 8], [0, 0], [8, 8], [0, 0], "greater")
    assert nobody.p_value == 1.0 and nobody.estimate == 0.0
    assert math.isnan(logrank([], [], [1], [1], "less").p_value)


# --------------------------------------------------------------------------- multiplicity


def test_holm_hand_values():
    adjusted = holm({"a": 0.01, "b": 0.04, "c": 0.03, "d": 0.005})
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 -> 0.02, 0.03, 0.06, 0.04 -> running max
    assert adjusted == pytest.approx({"a": 0.03, "b": 0.06, "c": 0.06, "d": 0.02})
    assert holm({"a": 0.6, "b": 0.7}) == {"a": 1.0, "b": 1.0}
    with_nan = holm({"a": 0.01, "b": float("nan"), "c": 0.04})
    assert with_nan["a"] == pytest.approx(0.02) and with_nan["c"] == pytest.approx(0.04)
    assert math.isnan(with_nan["b"])
    assert holm({}) == {}


# --------------------------------------------------------------------------- power


def test_minimum_p():
    assert minimum_p(5) == 1 / 32
    assert minimum_p(3, paired=False) == 1 / 20
    assert minimum_p(5, paired=False) == 1 / 252


@pytest.mark.slow
def test_seeds_for_power_against_a_sign_flip_simulation():
    """Effect 1, spread 1, alpha 0.05, paired: the noncentral t says 8 seeds (power 0.815;
    7 give 0.754). The exact sign-flip test, simulated 600 times at each n (seed 5):
    n=8: 0.808, n=7: 0.738."""
    n = seeds_for_power(1.0, 1.0, 0.05)
    assert n == 8
    assert t_power(n - 1, 1.0, 1.0, 0.05) < 0.8 <= t_power(n, 1.0, 1.0, 0.05)
    rng = np.random.default_rng(5)
    trials = 600
    error = math.sqrt(0.8 * 0.2 / trials)
    rates = {}
    for size in (n - 1, n):
        samples = rng.normal(1.0, 1.0, size=(trials, size))
        rates[size] = np.mean([paired_sign_flip(s, "greater").p_value <= 0.05 for s in samples])
    print("sign-flip power:", rates)
    assert rates[n] >= 0.8 - 2.5 * error
    assert rates[n - 1] < 0.8


def test_seeds_for_power_respects_the_exact_floor():
    # 2^-8 = 0.0039 > 0.05/14 = 0.0036 >= 2^-9
    assert seeds_for_power(100.0, 1.0, 0.05 / 14) == 9
    assert seeds_for_power(1.0, 0.0, 0.05 / 14) == 9
    # unpaired: 1/C(10, 5) = 1/252 > 0.0036 >= 1/C(12, 6) = 1/924
    assert seeds_for_power(100.0, 1.0, 0.05 / 14, paired=False) == 6
    assert seeds_for_power(1.0, 0.0, 0.05) == 5
    assert seeds_for_power(1.0, 0.0, 0.05, paired=False) == 3


def test_seeds_for_power_none_when_unpowered():
    assert seeds_for_power(0.0, 1.0, 0.05) is None
    assert seeds_for_power(-1.0, 1.0, 0.05) is None
    assert seeds_for_power(0.1, 1.0, 0.05, cap=20) is None
    assert seeds_for_power(100.0, 1.0, 0.05 / 14, cap=8) is None
    # unpaired needs more seeds per side than paired for the same effect and spread
    assert seeds_for_power(1.0, 1.0, 0.05, paired=False) > seeds_for_power(1.0, 1.0, 0.05)


# --------------------------------------------------------------------------- null simulation


@pytest.mark.slow
def test_null_rejection_rates_single_and_holm_family():
    """Paired normal differences with mean 0, n = 8, 1000 repetitions of a family of 5
    independent null endpoints (seed 2). Rejection at 0.05: endpoint 0 alone 0.059,
    any endpoint after Holm 0.040, any endpoint unadjusted 0.227. The exact test's level
    at n = 8 is 12/256 = 0.047."""
    rng = np.random.default_rng(2)
    reps, endpoints, n, alpha = 1000, 5, 8, 0.05
    samples = rng.normal(0.0, 1.0, size=(reps, endpoints, n))
    single, family, unadjusted = 0, 0, 0
    for rep in samples:
        p = {f"e{k}": paired_sign_flip(rep[k], "greater").p_value for k in range(endpoints)}
        single += p["e0"] <= alpha
        family += any(q <= alpha for q in holm(p).values())
        unadjusted += any(q <= alpha for q in p.values())
    print(
        f"null rejection: single {single / reps:.3f}, Holm family-wise {family / reps:.3f}, "
        f"unadjusted family-wise {unadjusted / reps:.3f}"
    )
    assert single / reps <= 0.065
    assert family / reps <= 0.065
    # without Holm, any of 5 rejects about 1 - (1 - 0.047)^5 = 0.21 of the time
    assert unadjusted / reps >= 0.15
