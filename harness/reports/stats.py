"""Pure statistics over per-seed arrays (in the spirit of rliable).

Every function takes arrays whose first axis is the seed and a numpy Generator, so
results are reproducible and nothing depends on hidden state.
"""

from __future__ import annotations

import warnings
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
