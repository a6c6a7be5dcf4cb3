"""Per-run scalar metrics: what tables and claims compare across seeds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field


class MetricSpec(BaseModel):
    """A metric by name with its parameters; e.g. `{name: steps_to_success, threshold: 0.9}`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Literal[
        "final_eval_success",
        "eval_success_auc",
        "steps_to_success",
        "eval_success_at_episode",
        "final_eval_return",
        "final_return",
        "return_variability",
    ]
    threshold: float = Field(default=0.9, ge=0, le=1, description="steps_to_success: success rate to reach")
    episode: int = Field(default=200, gt=0, description="eval_success_at_episode: training episodes")
    last: int = Field(default=10, gt=0, description="final_return: mean over the last N episodes")
    actor: str | None = Field(default=None, description="episode metrics: only this actor's episodes")

    def describe(self) -> str:
        extra = {
            "steps_to_success": f"(>= {self.threshold:g})",
            "eval_success_at_episode": f"(episode {self.episode})",
            "final_return": f"(last {self.last})",
        }.get(self.name, "")
        actor = f" [{self.actor}]" if self.actor else ""
        return f"{self.name}{extra}{actor}"


@dataclass(frozen=True)
class RunData:
    """One run's frames, as the loader gives them."""

    episodes: pd.DataFrame
    evaluations: pd.DataFrame
    budget_steps: int


def _episodes(run: RunData, spec: MetricSpec) -> pd.DataFrame:
    frame = run.episodes
    if frame.empty:
        return frame
    frame = frame[frame["complete"]] if "complete" in frame else frame
    if spec.actor is not None:
        frame = frame[frame["actor"] == spec.actor]
    return frame


def _final_eval_success(run: RunData, spec: MetricSpec) -> float:
    return float(run.evaluations["success_rate"].iloc[-1])


def _eval_success_auc(run: RunData, spec: MetricSpec) -> float:
    """Mean success over evaluations at equally spaced marks: the normalised area."""
    return float(run.evaluations["success_rate"].mean())


def _steps_to_success(run: RunData, spec: MetricSpec) -> float:
    """First evaluated real step with success >= threshold; a run that never gets there
    counts as its budget plus one evaluation period (censored), not as missing."""
    frame = run.evaluations
    reached = frame[frame["success_rate"] >= spec.threshold]
    if len(reached):
        return float(reached["step"].iloc[0])
    period = float(np.diff(frame["step"]).max()) if len(frame) > 1 else 0.0
    return float(run.budget_steps + period)


def _eval_success_at_episode(run: RunData, spec: MetricSpec) -> float:
    frame = run.evaluations
    before = frame[frame["episodes"] <= spec.episode]
    return float(before["success_rate"].iloc[-1]) if len(before) else float("nan")


def _final_eval_return(run: RunData, spec: MetricSpec) -> float:
    return float(run.evaluations["mean_return"].iloc[-1])


def _final_return(run: RunData, spec: MetricSpec) -> float:
    frame = _episodes(run, spec)
    return float(frame["return"].iloc[-spec.last :].mean()) if len(frame) else float("nan")


def _return_variability(run: RunData, spec: MetricSpec) -> float:
    """Std of episode-to-episode changes of the return over the second half of training:
    the paper's 'unstable, fluctuating ups and downs'."""
    frame = _episodes(run, spec)
    returns = frame["return"].to_numpy(dtype=float)
    half = returns[len(returns) // 2 :]
    return float(np.std(np.diff(half))) if len(half) > 2 else float("nan")


METRICS: dict[str, tuple[Callable[[RunData, MetricSpec], float], bool]] = {
    # name: (function, higher is better)
    "final_eval_success": (_final_eval_success, True),
    "eval_success_auc": (_eval_success_auc, True),
    "steps_to_success": (_steps_to_success, False),
    "eval_success_at_episode": (_eval_success_at_episode, True),
    "final_eval_return": (_final_eval_return, True),
    "final_return": (_final_return, True),
    "return_variability": (_return_variability, False),
}


def compute_metric(run: RunData, spec: MetricSpec) -> float:
    function, _ = METRICS[spec.name]
    if run.evaluations.empty and spec.name not in ("final_return", "return_variability"):
        return float("nan")
    return function(run, spec)


def higher_is_better(spec: MetricSpec) -> bool:
    return METRICS[spec.name][1]
