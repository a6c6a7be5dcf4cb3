"""Exact one-sided tests, intervals, survival estimates and seed counts for claim verdicts.

Pure functions over per-seed arrays, like `stats`: a claim is checked with a one-sided test
in its own direction, and a handful of seeds calls for exact (permutation) tests and
t intervals rather than percentile bootstraps, which cover too little at n = 5 (see the
tests). scipy.stats does the work wherever it has the method; only the t interval's
formula (for speed), Holm's step-down, the restricted mean's Greenwood variance and the
power search are written out here, each checked in the tests against hand values or scipy.

Conventions:

* `alternative` is the claim's direction: "greater" tests ``estimate > shift``, "less"
  ``estimate < shift``.
* A `TestResult`'s `estimate` and `interval` are on the unshifted quantity (mean of the
  differences, mean(x) - mean(y), a proportion, a restricted-mean difference), so the
  interval can be read against the same `shift`/bound the test used; the interval is a
  two-sided 95% one, whatever the test's direction.
* With n paired seeds no exact sign-flip p-value is below 2^-n (`minimum_p`): a claim
  tested at a level under that floor cannot pass however large the effect.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from reachbench.reports.stats import Interval

Alternative = Literal["greater", "less"]

#: Exact sign-flip enumeration up to this many pairs (2^16 = 65,536 flips).
EXACT_SIGN_FLIP_MAX_N = 16
#: Exact unpaired enumeration up to this many splits of the pooled values.
EXACT_SPLITS_MAX = 200_000
#: Monte-Carlo resamples beyond those: the p-value's standard error is at most
#: sqrt(0.25 / 100,000) = 0.0016.
MC_RESAMPLES = 100_000
#: Seed of the Monte-Carlo generator, so a verdict never changes between two reports.
MC_SEED = 20240601
CONFIDENCE = 0.95

_NAN = float("nan")


@dataclass(frozen=True)
class TestResult:
    """One one-sided test: the estimate, its p-value in the claim's direction, the seeds
    it used (one count, or one per side), the method in words, and a two-sided interval."""

    __test__ = False  # not a pytest test class despite the name

    estimate: float
    p_value: float
    n: int | tuple[int, int]
    method: str
    interval: Interval


def _as_array(values: np.ndarray | list[float]) -> np.ndarray:
    return np.asarray(values, dtype=float).reshape(-1)


def _check_alternative(alternative: str) -> None:
    if alternative not in ("greater", "less"):
        raise ValueError(f"alternative must be 'greater' or 'less', not {alternative!r}")


def _mean_statistic(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def _mean_difference(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


def _nan_interval(estimate: float = _NAN) -> Interval:
    return Interval(estimate, _NAN, _NAN)


# --------------------------------------------------------------------------- intervals


def t_interval(values: np.ndarray | list[float], confidence: float = CONFIDENCE) -> Interval:
    """Mean with its Student t interval, mean +- t(n-1) * s / sqrt(n).

    Exact coverage for normal seeds and close to it for mildly skewed ones at n = 5, where
    a percentile bootstrap covers ~85%. The same interval as
    scipy.stats.ttest_1samp(...).confidence_interval (the tests check it), written out
    because that call costs ten times more and every test result carries one. Zero spread
    gives the degenerate [m, m]; n = 1 has no spread, so its bounds are NaN.
    """
    values = _as_array(values)
    n = len(values)
    if n == 0:
        return _nan_interval()
    mean = float(values.mean())
    if n < 2:
        return _nan_interval(mean)
    if np.all(values == values[0]):
        return Interval(mean, mean, mean)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * float(values.std(ddof=1)) / math.sqrt(n)
    return Interval(mean, mean - half, mean + half)


def welch_interval(x: np.ndarray | list[float], y: np.ndarray | list[float], confidence: float = CONFIDENCE) -> Interval:
    """mean(x) - mean(y) with Welch's t interval (ttest_ind(equal_var=False)): no equal
    spreads assumed. Both sides constant gives [d, d]; a side with one seed, NaN bounds."""
    x, y = _as_array(x), _as_array(y)
    if len(x) == 0 or len(y) == 0:
        return _nan_interval()
    estimate = float(x.mean() - y.mean())
    if len(x) < 2 or len(y) < 2:
        return _nan_interval(estimate)
    if np.all(x == x[0]) and np.all(y == y[0]):
        return Interval(estimate, estimate, estimate)
    ci = stats.ttest_ind(x, y, equal_var=False).confidence_interval(confidence)
    return Interval(estimate, float(ci.low), float(ci.high))


def bca_interval(
    values: np.ndarray | list[float],
    statistic: Callable[..., float] = np.mean,
    rng: np.random.Generator | None = None,
    confidence: float = CONFIDENCE,
    resamples: int = 9999,
) -> Interval:
    """`statistic` with a bias-corrected and accelerated bootstrap interval (Efron 1987;
    scipy.stats.bootstrap(method='BCa')). Better coverage than the percentile bootstrap,
    still below nominal at a handful of seeds. A constant sample gives [s, s]; fewer than
    two seeds, or a sample whose jackknife is degenerate, NaN bounds.
    A `statistic` with an `axis` keyword (np.mean, np.median) is evaluated vectorized."""
    values = _as_array(values)
    if len(values) == 0:
        return _nan_interval()
    estimate = float(statistic(values))
    if len(values) < 2:
        return _nan_interval(estimate)
    if np.all(values == values[0]):
        return Interval(estimate, estimate, estimate)
    rng = np.random.default_rng(MC_SEED) if rng is None else rng
    with np.errstate(all="ignore"):
        try:
            ci = stats.bootstrap(
                (values,),
                statistic,
                n_resamples=resamples,
                confidence_level=confidence,
                method="BCa",
                rng=rng,
            ).confidence_interval
        except ValueError:
            return _nan_interval(estimate)
    return Interval(estimate, float(ci.low), float(ci.high))


# --------------------------------------------------------------------------- paired and one-sample tests


def minimum_p(n: int, paired: bool = True) -> float:
    """The smallest one-sided p-value an exact permutation test can give: 2^-n for n
    paired seeds (only the observed signs), 1/C(2n, n) for n seeds on each of two sides."""
    if n < 1:
        return 1.0
    return 2.0**-n if paired else 1.0 / math.comb(2 * n, n)


def paired_sign_flip(
    differences: np.ndarray | list[float],
    alternative: Alternative,
    shift: float = 0.0,
    *,
    rng: np.random.Generator | None = None,
) -> TestResult:
    """Exact sign-flip permutation test of the mean of paired differences against `shift`
    (Fisher 1935; scipy.stats.permutation_test, permutation_type='samples').

    Under the null that each difference minus `shift` is symmetric about 0, every pattern
    of signs is equally likely; the p-value is the share of the 2^n patterns whose mean is
    at least as extreme in the claim's direction as the observed one, so it is exact at
    any n and needs no normality. Non-inferiority ``diff > -margin`` is
    ``shift=-margin``; a threshold ``value > bound`` is the values with ``shift=bound``.
    A difference equal to `shift` flips to itself, so it adds nothing.

    All flips for n <= 16; beyond, 100,000 Monte-Carlo flips from a fixed seed (p-value
    error under 0.002, smallest p about 1e-5 rather than 2^-n). n = 0 gives p = NaN.
    """
    _check_alternative(alternative)
    d = _as_array(differences)
    n = len(d)
    interval = t_interval(d)
    if n == 0:
        return TestResult(_NAN, _NAN, 0, "sign-flip, no pairs", interval)
    centred = d - shift
    if np.all(centred == 0):
        # scipy agrees (every flip ties), but without the work of enumerating them
        return TestResult(interval.estimate, 1.0, n, f"exact sign-flip, {2**n} flips", interval)
    exact = n <= EXACT_SIGN_FLIP_MAX_N
    result = stats.permutation_test(
        (centred,),
        _mean_statistic,
        permutation_type="samples",
        vectorized=True,
        n_resamples=np.inf if exact else MC_RESAMPLES,
        alternative=alternative,
        rng=np.random.default_rng(MC_SEED) if rng is None else rng,
    )
    method = f"exact sign-flip, {2**n} flips" if exact else f"Monte-Carlo sign-flip, {MC_RESAMPLES} flips"
    return TestResult(interval.estimate, float(result.pvalue), n, method, interval)


def exact_signed_rank(differences: np.ndarray | list[float], alternative: Alternative, shift: float = 0.0) -> TestResult:
    """Wilcoxon's signed-rank test of differences minus `shift` (scipy.stats.wilcoxon).

    Ranks instead of values, so one wild seed moves it less than the sign-flip test.
    Differences equal to `shift` are dropped (Wilcoxon's convention), so n counts the rest.
    Without ties among the |differences| it uses the exact null distribution
    (method='exact'); with ties that table (of integer ranks) is wrong, so the exact
    permutation distribution of the tied-rank statistic is used instead.
    """
    _check_alternative(alternative)
    d = _as_array(differences)
    interval = t_interval(d)
    centred = d - shift
    nonzero = centred[centred != 0]
    n = len(nonzero)
    if n == 0:
        p = _NAN if len(d) == 0 else 1.0
        return TestResult(interval.estimate, p, 0, "signed-rank, no nonzero differences", interval)
    magnitudes = np.abs(nonzero)
    if len(np.unique(magnitudes)) == n:
        method, how = "exact", f"exact signed-rank, {2**n} sign patterns"
    elif n <= EXACT_SIGN_FLIP_MAX_N:
        method = stats.PermutationMethod(n_resamples=np.inf)
        how = f"exact signed-rank (tied ranks), {2**n} sign patterns"
    else:
        method = stats.PermutationMethod(n_resamples=MC_RESAMPLES, rng=np.random.default_rng(MC_SEED))
        how = f"Monte-Carlo signed-rank (tied ranks), {MC_RESAMPLES} sign patterns"
    result = stats.wilcoxon(nonzero, alternative=alternative, method=method)
    return TestResult(interval.estimate, float(result.pvalue), n, how, interval)


# --------------------------------------------------------------------------- unpaired


def unpaired_permutation(
    x: np.ndarray | list[float],
    y: np.ndarray | list[float],
    alternative: Alternative,
    shift: float = 0.0,
    *,
    rng: np.random.Generator | None = None,
) -> TestResult:
    """Permutation test of mean(x) - mean(y) against `shift` (Pitman 1937;
    scipy.stats.permutation_test, permutation_type='independent').

    Under the null that x - shift and y are exchangeable, every split of the pooled seeds
    into groups of their sizes is equally likely. All C(nx + ny, nx) splits when they are
    at most 200,000, else 100,000 Monte-Carlo splits from a fixed seed. The interval is
    Welch's. An empty side gives p = NaN.
    """
    _check_alternative(alternative)
    x, y = _as_array(x), _as_array(y)
    n = (len(x), len(y))
    interval = welch_interval(x, y)
    if len(x) == 0 or len(y) == 0:
        return TestResult(interval.estimate, _NAN, n, "permutation, an empty side", interval)
    splits = math.comb(len(x) + len(y), len(x))
    exact = splits <= EXACT_SPLITS_MAX
    result = stats.permutation_test(
        (x - shift, y),
        _mean_difference,
        permutation_type="independent",
        vectorized=True,
        n_resamples=np.inf if exact else MC_RESAMPLES,
        alternative=alternative,
        rng=np.random.default_rng(MC_SEED) if rng is None else rng,
    )
    method = f"exact permutation, {splits} splits" if exact else f"Monte-Carlo permutation, {MC_RESAMPLES} splits"
    return TestResult(interval.estimate, float(result.pvalue), n, method, interval)


# --------------------------------------------------------------------------- equivalence

#: Equivalence at the 5% level: two one-sided 5% tests, so the interval to read is a 90% one.
EQUIVALENCE_CONFIDENCE = 0.90


@dataclass(frozen=True)
class Equivalence:
    """mean(y) - mean(x), its Welch t interval at EQUIVALENCE_CONFIDENCE, and the p-value of
    the two one-sided tests that it lies within +-margin (NaN where a side has under two seeds)."""

    estimate: float
    interval: Interval
    p_value: float
    margin: float


def welch_equivalence(x: np.ndarray | list[float], y: np.ndarray | list[float], margin: float) -> Equivalence:
    """Schuirmann's two one-sided tests (TOST) of -margin < mean(y) - mean(x) < margin, each a
    Welch t test (scipy.stats.ttest_ind, equal_var=False: no equal spreads assumed). The
    p-value is the larger of the two; it is at most 5% exactly when the 90% Welch interval
    lies within +-margin. Where both sides are constant the difference is known: p is 0 when
    it lies strictly within the margin, else 1. A side with under two seeds has no spread to
    test with: p is NaN."""
    x, y = _as_array(x), _as_array(y)
    if len(x) == 0 or len(y) == 0:
        return Equivalence(_NAN, _nan_interval(), _NAN, margin)
    estimate = float(y.mean() - x.mean())
    if len(x) < 2 or len(y) < 2:
        return Equivalence(estimate, _nan_interval(estimate), _NAN, margin)
    if np.all(x == x[0]) and np.all(y == y[0]):
        return Equivalence(estimate, Interval(estimate, estimate, estimate), 0.0 if abs(estimate) < margin else 1.0, margin)
    ci = stats.ttest_ind(y, x, equal_var=False).confidence_interval(EQUIVALENCE_CONFIDENCE)
    above_lower = stats.ttest_ind(y + margin, x, equal_var=False, alternative="greater").pvalue
    below_upper = stats.ttest_ind(y - margin, x, equal_var=False, alternative="less").pvalue
    return Equivalence(estimate, Interval(estimate, float(ci.low), float(ci.high)), float(max(above_lower, below_upper)), margin)


# --------------------------------------------------------------------------- proportions


def proportion_test(successes: int, n: int, p0: float, alternative: Alternative) -> TestResult:
    """Exact binomial test of a success rate against `p0` (scipy.stats.binomtest), with
    the two-sided Clopper-Pearson interval on the rate. (binomtest's own proportion_ci
    follows the test's alternative and would be one-sided, so the interval comes from a
    two-sided call.) n = 0 gives NaN."""
    _check_alternative(alternative)
    if n == 0:
        return TestResult(_NAN, _NAN, 0, "exact binomial, no trials", _nan_interval())
    result = stats.binomtest(successes, n, p0, alternative=alternative)
    ci = stats.binomtest(successes, n, p0, alternative="two-sided").proportion_ci(CONFIDENCE, method="exact")
    rate = successes / n
    return TestResult(rate, float(result.pvalue), n, f"exact binomial, {n} trials", Interval(rate, float(ci.low), float(ci.high)))


# --------------------------------------------------------------------------- survival (steps to a level)


def _survival(times: np.ndarray, reached: np.ndarray):
    return stats.ecdf(stats.CensoredData(uncensored=times[reached], right=times[~reached])).sf


def kaplan_meier(times: np.ndarray | list[float], reached: np.ndarray | list[bool]) -> tuple[np.ndarray, np.ndarray]:
    """Kaplan-Meier estimate of P(not yet reached by t) from steps-to-a-level, a seed that
    never reached it within its budget being right-censored at that budget
    (scipy.stats.ecdf on CensoredData). Returns the distinct times at which some seed
    reached the level and the survival just after each; S(t) = 1 before the first.
    A seed censored at an event's time counts as still at risk at that time."""
    times, reached = _as_array(times), np.asarray(reached, dtype=bool).reshape(-1)
    if len(times) != len(reached):
        raise ValueError("times and reached differ in length")
    if not reached.any():
        return np.empty(0), np.empty(0)
    sf = _survival(times, reached)
    keep = np.isin(sf.quantiles, times[reached])
    return np.asarray(sf.quantiles[keep], dtype=float), np.asarray(sf.probabilities[keep], dtype=float)


def restricted_times(times: np.ndarray | list[float], reached: np.ndarray | list[bool], horizon: float) -> np.ndarray:
    """min(T, horizon) per seed, a seed censored at (or past) the horizon counting as the
    horizon: a paired or unpaired test can take these directly. A seed censored before the
    horizon has no such value (it might have reached the level before it), so that raises;
    use `restricted_mean` for those."""
    times, reached = _as_array(times), np.asarray(reached, dtype=bool).reshape(-1)
    if np.any(~reached & (times < horizon)):
        raise ValueError("a seed censored before the horizon has no restricted time")
    return np.minimum(times, horizon)


def _restricted_mean_and_se(times: np.ndarray, reached: np.ndarray, horizon: float) -> tuple[float, float]:
    """Area under the KM curve on [0, horizon] and its standard error.

    Greenwood-type variance (Klein & Moeschberger 2003, sec. 4.5): the sum over event times
    t_i < horizon of A_i^2 d_i / (n_i (n_i - d_i)), A_i being the area under the curve
    from t_i to the horizon. It is the plug-in variance (divisor n), so it is scaled by
    n / (n - 1): without censoring before the horizon the result is then exactly the
    sample standard error of min(T, horizon).
    """
    event_times, survival = kaplan_meier(times, reached)
    inside = event_times < horizon
    event_times, survival = event_times[inside], survival[inside]
    knots = np.concatenate([[0.0], event_times, [horizon]])
    levels = np.concatenate([[1.0], survival])
    pieces = levels * np.diff(knots)
    area = float(pieces.sum())
    after = np.cumsum(pieces[::-1])[::-1][1:]  # area from each event time to the horizon
    at_risk = np.array([np.sum(times >= t) for t in event_times])
    events = np.array([np.sum((times == t) & reached) for t in event_times])
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(after > 0, after**2 * events / (at_risk * (at_risk - events)), 0.0)
    n = len(times)
    variance = float(terms.sum()) * n / (n - 1) if n > 1 else _NAN
    return area, math.sqrt(variance)


def restricted_mean(
    times: np.ndarray | list[float],
    reached: np.ndarray | list[bool],
    horizon: float,
    confidence: float = CONFIDENCE,
) -> Interval:
    """Restricted mean steps-to-level up to `horizon`: the area under the Kaplan-Meier
    curve on [0, horizon] (Royston & Parmar 2013), which uses seeds censored before the
    horizon correctly. The interval is estimate +- t(n-1) * SE with a Greenwood SE (see
    `_restricted_mean_and_se`): when every censoring is at the horizon it equals the t
    interval of `restricted_times`. It is not clipped to [0, horizon]."""
    times, reached = _as_array(times), np.asarray(reached, dtype=bool).reshape(-1)
    n = len(times)
    if n == 0:
        return _nan_interval()
    area, se = _restricted_mean_and_se(times, reached, horizon)
    if n < 2:
        return _nan_interval(area)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * se
    return Interval(area, area - half, area + half)


def logrank(
    times_a: np.ndarray | list[float],
    reached_a: np.ndarray | list[bool],
    times_b: np.ndarray | list[float],
    reached_b: np.ndarray | list[bool],
    alternative: Alternative,
    horizon: float | None = None,
) -> TestResult:
    """Log-rank test (Mantel 1966; scipy.stats.logrank) of steps-to-level of A against B.

    `alternative` is about A's time to reach the level: "greater" claims A takes longer
    (A's survival curve above B's), "less" that A reaches it sooner. (scipy words it via
    the hazard, the other way round: its 'less' is "A survives longer".) The p-value is
    from the normal approximation, so it is rough at a handful of seeds. The estimate is
    the difference of restricted means up to `horizon` (default: the smaller of the two
    largest observed times) with a t interval on the summed Greenwood variances
    (min(na, nb) - 1 degrees of freedom, on the safe side).
    """
    _check_alternative(alternative)
    ta, tb = _as_array(times_a), _as_array(times_b)
    ra, rb = np.asarray(reached_a, dtype=bool).reshape(-1), np.asarray(reached_b, dtype=bool).reshape(-1)
    n = (len(ta), len(tb))
    if min(n) == 0:
        return TestResult(_NAN, _NAN, n, "log-rank, an empty side", _nan_interval())
    horizon = float(min(ta.max(), tb.max())) if horizon is None else float(horizon)
    mean_a, se_a = _restricted_mean_and_se(ta, ra, horizon)
    mean_b, se_b = _restricted_mean_and_se(tb, rb, horizon)
    estimate = mean_a - mean_b
    if min(n) >= 2:
        half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, min(n) - 1)) * math.hypot(se_a, se_b)
        interval = Interval(estimate, estimate - half, estimate + half)
    else:
        interval = _nan_interval(estimate)
    if not (ra.any() or rb.any()):
        return TestResult(estimate, 1.0, n, "log-rank, no seed reached the level", interval)
    scipy_alternative = "less" if alternative == "greater" else "greater"
    result = stats.logrank(
        stats.CensoredData(uncensored=ta[ra], right=ta[~ra]),
        stats.CensoredData(uncensored=tb[rb], right=tb[~rb]),
        alternative=scipy_alternative,
    )
    return TestResult(estimate, float(result.pvalue), n, "log-rank (normal approximation)", interval)


# --------------------------------------------------------------------------- multiplicity


def holm(p_values: Mapping[str, float]) -> dict[str, float]:
    """Holm's step-down adjusted p-values (Holm 1979): the i-th smallest of m p-values is
    multiplied by m - i + 1, then made monotone by a running maximum, and capped at 1.
    Rejecting where an adjusted p is <= alpha keeps the family-wise error at alpha under
    any dependence. NaN p-values (tests that could not run) are left out of the family
    (they do not raise m) and come back as NaN."""
    valid = {name: float(p) for name, p in p_values.items() if not math.isnan(float(p))}
    m = len(valid)
    adjusted: dict[str, float] = {}
    running = 0.0
    for rank, (name, p) in enumerate(sorted(valid.items(), key=lambda item: item[1])):
        running = max(running, min(1.0, (m - rank) * p))
        adjusted[name] = running
    return {name: adjusted.get(name, _NAN) for name in p_values}


# --------------------------------------------------------------------------- power


def t_power(n: int, effect: float, spread: float, alpha: float, paired: bool = True) -> float:
    """Power of the one-sided t test at level `alpha` for a true mean difference `effect`
    with per-seed standard deviation `spread` (noncentral t, scipy.stats.nct): n pairs,
    or n seeds on each side of an unpaired comparison."""
    df = n - 1 if paired else 2 * n - 2
    if df < 1:
        return _NAN
    noncentrality = effect / spread * math.sqrt(n if paired else n / 2)
    critical = stats.t.ppf(1 - alpha, df)
    return float(stats.nct.sf(critical, df, noncentrality))


def seeds_for_power(
    effect: float, spread: float, alpha: float, power: float = 0.8, cap: int = 20, paired: bool = True
) -> int | None:
    """The fewest seeds (2..cap; per side when unpaired) at which a one-sided test at
    level `alpha` detects a mean difference `effect` (> 0: in the claim's direction) with
    probability `power`, or None when even `cap` seeds do not.

    The power is the t test's (noncentral t); the exact permutation tests have about that
    power but cannot go below their floor, so n must also satisfy `minimum_p(n) <= alpha`.
    With zero spread a positive effect is always detected and the floor alone decides.
    An effect of zero or in the wrong direction is never detected: None.
    """
    if spread < 0:
        raise ValueError("spread must be >= 0")
    if not effect > 0:
        return None
    for n in range(2, cap + 1):
        if minimum_p(n, paired) > alpha:
            continue
        if spread == 0 or t_power(n, effect, spread, alpha, paired) >= power:
            return n
    return None


# --------------------------------------------------------------------------- simulation


def coverage(
    n: int,
    confidence: float,
    trials: int,
    rng: np.random.Generator,
    interval: Callable[[np.ndarray], Interval] | None = None,
) -> float:
    """Fraction of `trials` intervals, each from n standard-normal draws, that contain
    the true mean 0. `interval` maps a sample to an Interval; by default the t interval
    at `confidence`. Used to check the intervals' coverage by simulation."""
    make = (lambda sample: t_interval(sample, confidence)) if interval is None else interval
    samples = rng.normal(0.0, 1.0, size=(trials, n))
    hits = 0
    for sample in samples:
        bounds = make(sample)
        hits += bool(bounds.low <= 0.0 <= bounds.high)
    return hits / trials
