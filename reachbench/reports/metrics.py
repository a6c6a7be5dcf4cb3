"""Per-run scalar metrics: what tables and claims compare across seeds.

A metric that a run's log cannot give (a window the run never reached, a reachability
column that older logs lack) is NaN: missing, never 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

EpisodeQuantity = Literal["return", "success", "reached", "normalised_return", "return_per_goal"]


@dataclass(frozen=True)
class Metric:
    """A registered metric: how one run's log gives its value, and what its spec may say."""

    name: str
    compute: Callable[[RunData, MetricSpec], float]
    higher_is_better: bool = True
    #: An episode-window metric: the per-episode quantities it takes (the first is its default).
    quantities: tuple[EpisodeQuantity, ...] = ()
    #: An area under the evaluation curve: the evaluation column it reads.
    area_of: str | None = None
    #: A metric of a sweep of runs (one value per seed from its runs at several param values).
    sweep: bool = False
    #: Whether it reads training episodes only (it has a value for a run with no evaluation).
    episodes_only: bool = False
    #: What `describe` shows after the name, from the spec's parameters.
    label: Callable[[MetricSpec], str] | None = None


#: Every metric by name, in the order registered: the names suite files may use.
METRICS: dict[str, Metric] = {}


def metric(
    name: str,
    *,
    higher_is_better: bool = True,
    quantities: tuple[EpisodeQuantity, ...] = (),
    area_of: str | None = None,
    sweep: bool = False,
    episodes_only: bool = False,
    label: Callable[[MetricSpec], str] | None = None,
) -> Callable[[Callable], Callable]:
    """Register the decorated function `(RunData, MetricSpec) -> float` as the metric `name`:
    one function, and suite files can name it."""

    def register(compute: Callable[[RunData, MetricSpec], float]) -> Callable[[RunData, MetricSpec], float]:
        if name in METRICS:
            raise ValueError(f"metric {name!r} is registered twice")
        METRICS[name] = Metric(
            name, compute, higher_is_better, quantities, area_of, sweep, episodes_only or bool(quantities), label
        )
        return compute

    return register


def metric_names() -> tuple[str, ...]:
    return tuple(METRICS)


def _window_metrics() -> list[str]:
    return [m.name for m in METRICS.values() if m.quantities]


def _area_metrics() -> list[str]:
    return [m.name for m in METRICS.values() if m.area_of is not None]


def _name_enum(schema: dict[str, Any]) -> None:
    """The JSON Schema of a metric spec lists the registered names (editors complete them)."""
    schema["properties"]["name"]["enum"] = list(metric_names())


class MetricSpec(BaseModel):
    """A metric by name with its parameters; e.g. `{name: steps_to_success, threshold: 0.9}`.

    Evaluation metrics (`final_eval_*`, `eval_*`, `steps_to_success`) read the run's
    deterministic evaluations; `*_reached*` is section 4.3.4's reachability (the goal
    reached at some step of the episode, not only at its last), NaN for logs written before
    it was recorded. An area (`eval_*_auc`) with a `window` in real steps is the trapezoid
    area of the evaluation curve over the window divided by its length, so runs evaluated
    at different periods are compared on the same quantity. Episode-window metrics read the
    run's complete training episodes (of `actor` where given), numbered 1..n within that
    selection as the figures number them, over `window`. `param_to_reach` and `param_mean`
    are metrics of a sweep of runs, not of one run.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_extra=_name_enum)

    name: str = Field(description="a registered metric (`reachbench.reports.metrics.METRICS`)")
    threshold: float = Field(default=0.9, ge=0, le=1, description="steps_to_success: success rate to reach")
    episode: int = Field(default=200, gt=0, description="eval_*_at_episode: training episodes")
    last: int = Field(default=10, gt=0, description="final_return: mean over the last N episodes")
    actor: str | None = Field(default=None, description="episode metrics: only this actor's episodes")
    window: tuple[int, int] | None = Field(
        default=None,
        description=(
            "episode-window metrics: [first, last] of the actor's own episodes, 1-based and inclusive; "
            "a run with fewer episodes has no value. Default: the second half of its episodes"
        ),
    )
    window_unit: Literal["episodes", "steps"] = Field(
        default="episodes",
        description=(
            "episode-window metrics: `window` counts the actor's own episodes, or real steps (the episodes "
            "that end within [first, last] real steps: runs compared at equal real steps, whatever their "
            "episodes' lengths; a run that stopped before `last` has no value)"
        ),
    )
    quantity: EpisodeQuantity | None = Field(
        default=None,
        description=(
            "episode-window metrics: the per-episode quantity. return; success (final step); reached "
            "(at some step); normalised_return (return / distance from grip to goal at the episode's "
            "start, so it does not scale with how far the goal was); return_per_goal (return / goals "
            "reached, where goals reached = goal changes within the episode + final success, and an "
            "episode that reached none counts its return against one goal). Each metric allows only "
            "some: return_variability return; success_variability success (default) or reached; "
            "normalised_return_variability normalised_return; episode_spread any (default return); "
            "episode_success_rate success; episode_reached_rate reached; episode_return return; "
            "return_per_goal return_per_goal. return_per_goal charges the steps after an episode's last "
            "goal change to its last goal: an actor that reaches one goal and holds it for the rest of "
            "the episode pays for the holding, one that chains goals does not"
        ),
    )
    param: str | None = Field(default=None, description="param_to_reach, param_mean: the swept param (without 'params.')")
    of: MetricSpec | None = Field(
        default=None,
        description="param_to_reach: the per-run metric that must reach `level`; param_mean: the per-run metric averaged over the sweep",
    )
    level: float | None = Field(default=None, description="param_to_reach: the value `of` must reach (>=)")

    @field_validator("name")
    @classmethod
    def _registered(cls, value: str) -> str:
        if value not in METRICS:
            raise ValueError(f"unknown metric '{value}' (allowed: {', '.join(metric_names())})")
        return value

    @field_validator("of", mode="before")
    @classmethod
    def _of_by_name(cls, value: Any) -> Any:
        return {"name": value} if isinstance(value, str) else value

    @model_validator(mode="after")
    def _fields_fit_the_metric(self) -> MetricSpec:
        registered = METRICS[self.name]
        if self.window is not None:
            if not registered.quantities and registered.area_of is None:
                raise ValueError(
                    f"window belongs to an episode-window metric ({', '.join(_window_metrics())}) "
                    f"or an evaluation area ({', '.join(_area_metrics())})"
                )
            if registered.area_of is not None and self.window_unit != "steps":
                raise ValueError(f"{self.name}: an evaluation area's window counts real steps (window_unit: steps)")
            first, last = self.window
            # Evaluation areas start at step 0 (the evaluation before any training).
            lowest = 0 if registered.area_of is not None else 1
            if first < lowest or last < first:
                raise ValueError(f"window {list(self.window)}: needs {lowest} <= first <= last")
        if self.window_unit == "steps" and self.window is None:
            raise ValueError("window_unit steps needs a window")
        if self.quantity is not None and self.quantity not in registered.quantities:
            raise ValueError(
                f"quantity '{self.quantity}' is not allowed for {self.name} (allowed: {', '.join(registered.quantities) or 'none'})"
            )
        sweep = (self.param, self.of, self.level)
        if self.name == "param_to_reach":
            if None in sweep:
                raise ValueError("param_to_reach needs param, of and level")
        elif self.name == "param_mean":
            if self.param is None or self.of is None or self.level is not None:
                raise ValueError("param_mean needs param and of (and no level)")
        elif any(v is not None for v in sweep):
            raise ValueError("param, of and level belong to param_to_reach (param and of to param_mean)")
        if self.of is not None and METRICS[self.of.name].sweep:
            raise ValueError(f"{self.name}: `of` must be a metric of one run")
        return self

    @property
    def per_run(self) -> bool:
        """Whether one run's log gives the value (a sweep metric needs a sweep of runs)."""
        return not METRICS[self.name].sweep

    def episode_quantity(self) -> EpisodeQuantity:
        return self.quantity or METRICS[self.name].quantities[0]

    def describe(self) -> str:
        registered = METRICS[self.name]
        extra = registered.label(self) if registered.label is not None else ""
        if registered.area_of is not None and self.window is not None:
            extra = f"(steps {self.window[0]}-{self.window[1]})"
        if registered.quantities:
            window = f"{self.window_unit} {self.window[0]}-{self.window[1]}" if self.window else "second half"
            quantity = f"{self.episode_quantity()}, " if len(registered.quantities) > 1 else ""
            extra = f"({quantity}{window})"
        actor = f" [{self.actor}]" if self.actor else ""
        return f"{self.name}{extra}{actor}"


@dataclass(frozen=True)
class RunData:
    """One run's frames, as the loader gives them."""

    episodes: pd.DataFrame
    evaluations: pd.DataFrame
    budget_steps: int


def column(frame: pd.DataFrame, name: str) -> np.ndarray:
    """A column as floats; all NaN when the log predates it (never zeros)."""
    if name not in frame:
        return np.full(len(frame), np.nan)
    return frame[name].to_numpy(dtype=float, na_value=np.nan)


def _episodes(run: RunData, spec: MetricSpec) -> pd.DataFrame:
    frame = run.episodes
    if frame.empty:
        return frame
    frame = frame[frame["complete"]] if "complete" in frame else frame
    if spec.actor is not None:
        frame = frame[frame["actor"] == spec.actor]
    return frame


def goals_reached(goal: np.ndarray, final_success: bool) -> int:
    """Goals reached in one episode: each change of the desired goal within the episode
    (reach-next draws a new goal when one is reached) plus the final goal if reached."""
    goal = np.asarray(goal, dtype=float)
    changes = int(np.any(np.abs(np.diff(goal, axis=0)) > 1e-9, axis=1).sum()) if len(goal) > 1 else 0
    return changes + int(bool(final_success))


def initial_distance(grip: np.ndarray, goal: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(grip, dtype=float)[0] - np.asarray(goal, dtype=float)[0]))


def episode_quantity(frame: pd.DataFrame, quantity: EpisodeQuantity) -> np.ndarray:
    """One value per episode row of `frame`."""
    if quantity in ("return", "success", "reached"):
        return column(frame, quantity)
    returns = column(frame, "return")
    if quantity == "normalised_return":
        distances = np.array([initial_distance(g, q) for g, q in zip(frame["grip"], frame["goal"])], dtype=float)
        # A goal that starts under the grip has no scale to normalise by.
        return np.where(distances > 1e-6, returns / np.maximum(distances, 1e-6), np.nan)
    goals = np.array([goals_reached(q, s) for q, s in zip(frame["goal"], frame["success"])], dtype=float)
    return returns / np.maximum(goals, 1.0)


def _window_values(run: RunData, spec: MetricSpec) -> np.ndarray:
    """The metric's per-episode quantity over its window; empty when the run is too short."""
    frame = _episodes(run, spec)
    if frame.empty:
        return np.zeros(0)
    if spec.window is None:
        frame = frame.iloc[len(frame) // 2 :]
    elif spec.window_unit == "steps":
        first, last = spec.window
        if run.episodes["end_step"].max() < last:
            return np.zeros(0)
        frame = frame[(frame["end_step"] >= first) & (frame["end_step"] <= last)]
    else:
        first, last = spec.window
        if len(frame) < last:
            return np.zeros(0)
        frame = frame.iloc[first - 1 : last]
    return episode_quantity(frame, spec.episode_quantity())


def _std_of_changes(run: RunData, spec: MetricSpec) -> float:
    """Std of episode-to-episode changes over the window: the paper's 'unstable,
    fluctuating ups and downs'."""
    values = _window_values(run, spec)
    return float(np.std(np.diff(values))) if len(values) > 2 else float("nan")


def _spread(run: RunData, spec: MetricSpec) -> float:
    values = _window_values(run, spec)
    return float(np.std(values)) if len(values) > 1 else float("nan")


def _window_mean(run: RunData, spec: MetricSpec) -> float:
    values = _window_values(run, spec)
    return float(np.mean(values)) if len(values) else float("nan")


def _final(run: RunData, column_name: str) -> float:
    return float(column(run.evaluations, column_name)[-1])


def _area(run: RunData, spec: MetricSpec) -> float:
    """Without a window: the mean over evaluations at equally spaced marks (the normalised
    area under the curve). With one: see `window_area`."""
    name = METRICS[spec.name].area_of
    assert name is not None
    if spec.window is None:
        return float(np.mean(column(run.evaluations, name)))
    return window_area(run.evaluations["step"].to_numpy(dtype=float), column(run.evaluations, name), spec.window)


def window_area(steps: np.ndarray, values: np.ndarray, window: tuple[int, int]) -> float:
    """The trapezoid area of the curve (steps, values) over [first, last] real steps divided
    by the window's length: the curve's mean height there, whatever the evaluation period.
    The curve is interpolated linearly at the window's ends; NaN when the run's evaluations
    do not cover the window."""
    first, last = window
    keep = ~np.isnan(values)
    steps, values = steps[keep], values[keep]
    if len(steps) == 0 or steps[0] > first or steps[-1] < last:
        return float("nan")
    if first == last:
        return float(np.interp(first, steps, values))
    inside = (steps > first) & (steps < last)
    xs = np.concatenate([[first], steps[inside], [last]])
    ys = np.concatenate([[np.interp(first, steps, values)], values[inside], [np.interp(last, steps, values)]])
    return float(np.sum((xs[1:] - xs[:-1]) * (ys[1:] + ys[:-1]) / 2.0) / (last - first))


def _at_episode(run: RunData, spec: MetricSpec, column_name: str) -> float:
    frame = run.evaluations
    before = column(frame, column_name)[frame["episodes"].to_numpy() <= spec.episode]
    return float(before[-1]) if len(before) else float("nan")


def reached_threshold(run: RunData, spec: MetricSpec) -> bool:
    return bool((column(run.evaluations, "success_rate") >= spec.threshold).any())


def _at_episode_label(spec: MetricSpec) -> str:
    return f"(episode {spec.episode})"


# The metrics, each registered by name with its direction and kind.


@metric("final_eval_success")
def final_eval_success(run: RunData, spec: MetricSpec) -> float:
    return _final(run, "success_rate")


metric("eval_success_auc", area_of="success_rate")(_area)
metric("eval_return_auc", area_of="mean_return")(_area)


@metric("reached_success", label=lambda spec: f"(>= {spec.threshold:g} within the budget)")
def reached_success(run: RunData, spec: MetricSpec) -> float:
    """1 when an evaluation within the budget reached `threshold`, else 0: a seed scored as
    reached or not, which needs no assumption about when a censored seed would have."""
    return 1.0 if reached_threshold(run, spec) else 0.0


@metric("steps_to_success", higher_is_better=False, label=lambda spec: f"(>= {spec.threshold:g})")
def steps_to_success(run: RunData, spec: MetricSpec) -> float:
    """First evaluated real step with success >= threshold; a run that never gets there
    counts as its budget plus one evaluation period (censored), not as missing."""
    frame = run.evaluations
    reached = frame[column(frame, "success_rate") >= spec.threshold]
    if len(reached):
        return float(reached["step"].iloc[0])
    horizon = censoring_horizon(run, spec)
    assert horizon is not None
    return horizon


@metric("eval_success_at_episode", label=_at_episode_label)
def eval_success_at_episode(run: RunData, spec: MetricSpec) -> float:
    return _at_episode(run, spec, "success_rate")


@metric("final_eval_return")
def final_eval_return(run: RunData, spec: MetricSpec) -> float:
    return _final(run, "mean_return")


@metric("final_eval_reached")
def final_eval_reached(run: RunData, spec: MetricSpec) -> float:
    return _final(run, "reached_rate")


metric("eval_reached_auc", area_of="reached_rate")(_area)


@metric("eval_reached_at_episode", label=_at_episode_label)
def eval_reached_at_episode(run: RunData, spec: MetricSpec) -> float:
    return _at_episode(run, spec, "reached_rate")


@metric("final_return", episodes_only=True, label=lambda spec: f"(last {spec.last})")
def final_return(run: RunData, spec: MetricSpec) -> float:
    frame = _episodes(run, spec)
    return float(frame["return"].iloc[-spec.last :].mean()) if len(frame) else float("nan")


metric("return_variability", higher_is_better=False, quantities=("return",))(_std_of_changes)
metric("success_variability", higher_is_better=False, quantities=("success", "reached"))(_std_of_changes)
metric("normalised_return_variability", higher_is_better=False, quantities=("normalised_return",))(_std_of_changes)
metric(
    "episode_spread", higher_is_better=False, quantities=("return", "success", "reached", "normalised_return", "return_per_goal")
)(_spread)
metric("episode_success_rate", quantities=("success",))(_window_mean)
metric("episode_reached_rate", quantities=("reached",))(_window_mean)
metric("episode_return", quantities=("return",))(_window_mean)
metric("return_per_goal", quantities=("return_per_goal",))(_window_mean)


def _not_per_run(run: RunData, spec: MetricSpec) -> float:
    raise ValueError(f"{spec.name} is a metric of a sweep of runs, not of one run")


metric(
    "param_to_reach",
    higher_is_better=False,
    sweep=True,
    label=lambda spec: f"({spec.param} for {spec.of.describe()} >= {spec.level:g})" if spec.of is not None else "",
)(_not_per_run)
# Its direction is its `of` metric's (see higher_is_better).
metric("param_mean", sweep=True, label=lambda spec: f"({spec.of.describe()} over {spec.param})" if spec.of is not None else "")(
    _not_per_run
)


def compute_metric(run: RunData, spec: MetricSpec) -> float:
    registered = METRICS[spec.name]
    if run.evaluations.empty and not registered.episodes_only:
        return float("nan")
    return registered.compute(run, spec)


def is_censored(run: RunData, spec: MetricSpec) -> bool:
    """Whether the run's value is a bound rather than a measurement (steps_to_success of a
    run that never got there)."""
    return spec.name == "steps_to_success" and not run.evaluations.empty and not reached_threshold(run, spec)


def higher_is_better(spec: MetricSpec) -> bool:
    if spec.name == "param_mean" and spec.of is not None:
        return higher_is_better(spec.of)
    return METRICS[spec.name].higher_is_better


def censoring_horizon(run: RunData, spec: MetricSpec) -> float | None:
    """Where a censored value of `spec` sits (steps_to_success: the budget plus one evaluation
    period), or None for a metric that is never censored. Every censored value sits at this
    horizon, so min(T, horizon) is known for every seed: a test on it compares restricted
    mean times to the level, exactly."""
    if spec.name != "steps_to_success" or run.evaluations.empty:
        return None
    frame = run.evaluations
    period = float(np.diff(frame["step"]).max()) if len(frame) > 1 else 0.0
    return float(run.budget_steps + period)
