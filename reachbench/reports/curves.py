"""Per-seed curves on a common x grid, aggregated into a mean and a bootstrap band; and
sweep curves: a per-run metric at each value of a swept param."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from reachbench.reports.data import LoadedRun
from reachbench.reports.metrics import RunData, column, compute_metric
from reachbench.reports.report_spec import CurveSpec, FigureSpec
from reachbench.reports.stats import bootstrap_mean_ci, mean_interval, moving_average

GRID_POINTS = 200
EVAL_COLUMNS = {"eval_success": "success_rate", "eval_return": "mean_return", "eval_reached": "reached_rate"}


@dataclass(frozen=True)
class AggregateCurve:
    x: np.ndarray
    mean: np.ndarray  # over the seeds that have a value at x
    low: np.ndarray  # band: NaN where not every seed has a value
    high: np.ndarray
    seeds: int
    complete: np.ndarray  # bool: every seed has a value at x

    @property
    def ragged(self) -> bool:
        return not bool(self.complete.all())


def run_curve(run: RunData, figure: FigureSpec, curve: CurveSpec) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of one run, as the figure declares its axes; y is NaN where the log lacks
    the quantity (reachability in older logs)."""
    if figure.y in EVAL_COLUMNS:
        frame = run.evaluations
        if frame.empty:
            return np.zeros(0), np.zeros(0)
        y = column(frame, EVAL_COLUMNS[str(figure.y)])
        x = frame["episodes" if figure.x == "episodes" else "step"].to_numpy(dtype=float)
        return x, y
    frame = run.episodes
    if frame.empty:
        return np.zeros(0), np.zeros(0)
    frame = frame[frame["complete"]]
    if curve.actor is not None:
        frame = frame[frame["actor"] == curve.actor]
    y = column(frame, "return" if figure.y == "return" else "success")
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
    otherwise each is sampled on a common grid. Curves without any value are left out.

    Where seeds ended at different lengths, the mean of the survivors would pass for the
    mean of all: there the band is cut (NaN) and `complete` is False, for the renderer to
    draw that stretch apart.
    """
    curves = [(x, y) for x, y in curves if len(x) and not np.isnan(y).all()]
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
    complete = ~np.isnan(stacked).any(axis=0)
    return AggregateCurve(grid, mean, np.where(complete, low, np.nan), np.where(complete, high, np.nan), len(curves), complete)


@dataclass(frozen=True)
class SweepCurve:
    x: np.ndarray  # the param's values, ascending
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seeds: np.ndarray  # seeds with a value at each x


def sweep_curve(runs: list[LoadedRun], figure: FigureSpec, rng: np.random.Generator) -> SweepCurve | None:
    """The figure's metric at each value of its swept param: mean over seeds, 95% interval."""
    param = figure.sweep_param
    assert param is not None
    by_value: dict[float, list[float]] = defaultdict(list)
    for run in runs:
        if run.data is not None:
            value = compute_metric(run.data, figure.metric)
            if not np.isnan(value):
                by_value[float(run.run.config.params[param])].append(value)
    if not by_value:
        return None
    xs = sorted(by_value)
    intervals = [mean_interval(np.array(by_value[x]), rng) for x in xs]
    return SweepCurve(
        x=np.array(xs),
        mean=np.array([i.estimate for i in intervals]),
        low=np.array([i.low for i in intervals]),
        high=np.array([i.high for i in intervals]),
        seeds=np.array([len(by_value[x]) for x in xs]),
    )
