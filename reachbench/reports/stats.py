"""Pure statistics over per-seed arrays (in the spirit of rliable).

Every function takes arrays whose first axis is the seed and a numpy Generator, so
results are reproducible and nothing depends on hidden state.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

DEFAULT_RESAMPLES = 2000


@dataclass(frozen=True)
class Interval:
    estimate: float
    low: float
    high: float

    def fmt(self, digits: int = 2) -> str:
        if np.isnan(self.estimate):
            return "n/a"
        return f"{self.estimate:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def bootstrap_mean_ci(
    values: np.ndarray, rng: np.random.Generator, confidence: float = 0.95, resamples: int = DEFAULT_RESAMPLES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over seeds (axis 0) with a percentile-bootstrap interval over seeds.

    `values` has shape (seeds, ...); NaNs (a seed without a value at that point) are
    ignored. Returns (mean, low, high), each of shape `values.shape[1:]`.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    if n == 0:
        empty = np.full(values.shape[1:], np.nan)
        return empty, empty.copy(), empty.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        mean = np.nanmean(values, axis=0)
        indices = rng.integers(0, n, size=(resamples, n))
        boot = np.nanmean(values[indices], axis=1)
        tail = (1.0 - confidence) / 2.0 * 100.0
        low, high = np.nanpercentile(boot, [tail, 100.0 - tail], axis=0)
    return mean, low, high


def mean_interval(values: np.ndarray, rng: np.random.Generator, confidence: float = 0.95) -> Interval:
    mean, low, high = bootstrap_mean_ci(np.asarray(values, dtype=float).reshape(-1), rng, confidence)
    return Interval(float(mean), float(low), float(high))


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) for a random seed of each group, ties counting one half (rliable's
    probability of improvement for one task)."""
    x, y = np.asarray(x, dtype=float)[:, None], np.asarray(y, dtype=float)[None, :]
    return float(np.mean((x > y) + 0.5 * (x == y)))


def probability_of_improvement_ci(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator, confidence: float = 0.95, resamples: int = DEFAULT_RESAMPLES
) -> Interval:
    """P(X > Y) with a bootstrap interval, resampling the seeds of each group independently."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    estimate = probability_of_improvement(x, y)
    xi = rng.integers(0, len(x), size=(resamples, len(x)))
    yi = rng.integers(0, len(y), size=(resamples, len(y)))
    xs, ys = x[xi][:, :, None], y[yi][:, None, :]
    boot = np.mean((xs > ys) + 0.5 * (xs == ys), axis=(1, 2))
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(estimate, float(low), float(high))


def difference_ci(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator, confidence: float = 0.95, resamples: int = DEFAULT_RESAMPLES
) -> Interval:
    """mean(X) - mean(Y) with a bootstrap interval over the seeds of each group."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    xi = rng.integers(0, len(x), size=(resamples, len(x)))
    yi = rng.integers(0, len(y), size=(resamples, len(y)))
    boot = x[xi].mean(axis=1) - y[yi].mean(axis=1)
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(float(x.mean() - y.mean()), float(low), float(high))


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average along the last axis; the first points average what exists."""
    values = np.asarray(values, dtype=float)
    if window <= 1 or values.shape[-1] == 0:
        return values
    cumulative = np.cumsum(np.nan_to_num(values), axis=-1)
    counts = np.cumsum(~np.isnan(values), axis=-1)
    shifted = np.concatenate([np.zeros(values.shape[:-1] + (window,)), cumulative], axis=-1)[..., : values.shape[-1]]
    shifted_counts = np.concatenate([np.zeros(values.shape[:-1] + (window,)), counts], axis=-1)[..., : values.shape[-1]]
    with np.errstate(invalid="ignore", divide="ignore"):
        result = (cumulative - shifted) / (counts - shifted_counts)
    return np.where(np.isnan(values), np.nan, result)


def seeded_rng(key: str) -> np.random.Generator:
    """A generator that depends only on `key` (a claim check's or a figure's id), so an
    interval never depends on which other figures or claims were computed before it."""
    digest = hashlib.sha256(key.encode()).digest()
    return np.random.default_rng(np.random.SeedSequence(list(np.frombuffer(digest, dtype=np.uint32))))


def interquartile_mean(values: np.ndarray) -> float:
    """Mean of the middle 50% of the values: the lowest and the highest floor(n/4) are
    dropped (scipy's trim_mean(values, 0.25), which rliable's IQM uses)."""
    ordered = np.sort(np.asarray(values, dtype=float).reshape(-1))
    if len(ordered) == 0:
        return float("nan")
    cut = len(ordered) // 4
    return float(ordered[cut : len(ordered) - cut].mean())


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float],
    rng: np.random.Generator,
    confidence: float = 0.95,
    resamples: int = DEFAULT_RESAMPLES,
) -> Interval:
    """`statistic` of a (runs, tasks) score matrix with rliable's stratified bootstrap: the
    runs of each task (column) are resampled independently, so every resample keeps every
    task. A 1-d array is one task."""
    scores = np.asarray(scores, dtype=float)
    scores = scores[:, None] if scores.ndim == 1 else scores
    runs, tasks = scores.shape
    if runs == 0:
        return Interval(float("nan"), float("nan"), float("nan"))
    rows = rng.integers(0, runs, size=(resamples, runs, tasks))
    boot = np.array([statistic(scores[rows[b], np.arange(tasks)]) for b in range(resamples)])
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(statistic(scores), float(low), float(high))


def iqm_interval(values: np.ndarray, rng: np.random.Generator, confidence: float = 0.95) -> Interval:
    """IQM over seeds with a stratified-bootstrap interval (one task: the seeds are resampled)."""
    return stratified_bootstrap_ci(np.asarray(values, dtype=float).reshape(-1), interquartile_mean, rng, confidence)


def performance_profile(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """rliable's run-score distribution: for each tau, the fraction of runs whose score is
    strictly above tau."""
    scores = np.asarray(scores, dtype=float).reshape(-1)
    taus = np.asarray(taus, dtype=float)
    if len(scores) == 0:
        return np.full(taus.shape, np.nan)
    return (scores[None, :] > taus[:, None]).mean(axis=1)


def performance_profile_ci(
    scores: np.ndarray,
    taus: np.ndarray,
    rng: np.random.Generator,
    confidence: float = 0.95,
    resamples: int = DEFAULT_RESAMPLES,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The profile with a pointwise bootstrap band over runs: (profile, low, high)."""
    scores = np.asarray(scores, dtype=float).reshape(-1)
    profile = performance_profile(scores, taus)
    if len(scores) == 0:
        return profile, profile.copy(), profile.copy()
    resampled = scores[rng.integers(0, len(scores), size=(resamples, len(scores)))]
    boot = (resampled[:, None, :] > np.asarray(taus, dtype=float)[None, :, None]).mean(axis=2)
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(boot, [tail, 100.0 - tail], axis=0)
    return profile, low, high


def ratio_ci(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator, confidence: float = 0.95, resamples: int = DEFAULT_RESAMPLES
) -> Interval:
    """mean(X) / mean(Y) with a bootstrap interval over the seeds of each group; both
    groups must be positive (a ratio of a sign-changing mean means nothing)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if (x <= 0).any() or (y <= 0).any():
        raise ValueError("ratio_ci needs positive values on both sides")
    xi = rng.integers(0, len(x), size=(resamples, len(x)))
    yi = rng.integers(0, len(y), size=(resamples, len(y)))
    boot = x[xi].mean(axis=1) / y[yi].mean(axis=1)
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(float(x.mean() / y.mean()), float(low), float(high))


def seeds_to_settle(interval: Interval, bound: float, seeds: float) -> float:
    """Seeds (per side) at which an interval around the same estimate would leave `bound`
    out, its width shrinking as 1/sqrt(seeds): ``seeds * (reach / gap)^2``, with `gap` the
    estimate's distance to the bound and `reach` the interval's extent from the estimate
    toward it. inf when the estimate sits on the bound; `seeds` when the bound is out already.
    `seeds` may be fractional: `effective_seeds` of a comparison with unequal sides.
    A rough guide (a percentile bootstrap over a handful of seeds is itself noisy)."""
    gap = interval.estimate - bound
    if gap == 0 or math.isnan(gap):
        return math.inf
    reach = interval.estimate - interval.low if gap > 0 else interval.high - interval.estimate
    if reach < abs(gap):
        return float(seeds)
    # round: 0.15 / 0.05 is 3 + 4e-16
    return float(max(math.floor(seeds) + 1, math.ceil(round(seeds * (reach / abs(gap)) ** 2, 9))))


def effective_seeds(better: int, worse: int) -> float:
    """The seeds per side of an equal comparison as wide as one of `better` vs `worse` seeds:
    a difference's variance goes as 1/better + 1/worse, so it is their harmonic mean (5 vs 3
    is as wide as 3.75 vs 3.75, not 5 vs 5)."""
    return 2 * better * worse / (better + worse)
