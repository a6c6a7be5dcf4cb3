"""Per-seed curves on a common x grid, aggregated into a mean and a bootstrap band."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.reports.metrics import RunData
from harness.reports.spec import CurveSpec, FigureSpec
from harness.reports.stats import bootstrap_mean_ci, moving_average

GRID_POINTS = 200


@dataclass(frozen=True)
class AggregateCurve:
    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seeds: int


def run_curve(run: RunData, figure: FigureSpec, curve: CurveSpec) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of one run, as the figure declares its axes."""
    if figure.y.startswith("eval_"):
        frame = run.evaluations
        y = frame["success_rate" if figure.y == "eval_success" else "mean_return"].to_numpy(dtype=float)
        x = frame["episodes" if figure.x == "episodes" else "step"].to_numpy(dtype=float)
        return x, y
    frame = run.episodes
    if frame.empty:
        return np.zeros(0), np.zeros(0)
    frame = frame[frame["complete"]]
    if curve.actor is not None:
        frame = frame[frame["actor"] == curve.actor]
    y = frame["return" if figure.y == "return" else "success"].to_numpy(dtype=float)
    y = moving_average(y, figure.smooth)
    # Episodes are numbered 1..n within the selection (an actor's own episodes, say).
    x = np.arange(1, len(y) + 1, dtype=float) if figure.x == "episodes" else frame["end_step"].to_numpy(dtype=float)
    return x, y


def _sample_previous(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The last value at or before each grid point (NaN before the first and past the end)."""
    index = np.searchsorted(x, grid, side="right") - 1
    values = np.where(index >= 0, y[np.clip(index, 0, None)], np.nan)
    return np.where(grid > x[-1], np.nan, values) if len(x) else np.full(grid.shape, np.nan)


def aggregate(curves: list[tuple[np.ndarray, np.ndarray]], rng: np.random.Generator) -> AggregateCurve | None:
    """Mean over seeds with a 95% bootstrap band; seeds sharing x are stacked as they are,
    otherwise each is sampled on a common grid."""
    curves = [(x, y) for x, y in curves if len(x)]
    if not curves:
        return None
    same_x = all(len(x) == len(curves[0][0]) and np.array_equal(x, curves[0][0]) for x, _ in curves)
    if same_x:
        grid = curves[0][0]
        stacked = np.stack([y for _, y in curves])
    else:
        grid = np.linspace(min(x[0] for x, _ in curves), max(x[-1] for x, _ in curves), GRID_POINTS)
        stacked = np.stack([_sample_previous(x, y, grid) for x, y in curves])
    mean, low, high = bootstrap_mean_ci(stacked, rng)
    return AggregateCurve(grid, mean, low, high, seeds=len(curves))
