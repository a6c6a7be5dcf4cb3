"""The types the harness and an algorithm share, with no harness module below them.

`reachbench.core.algorithm`, `reachbench.core.protocol` and `reachbench.runlog.writer` all speak these types;
defining them here, on top of numpy and gymnasium only, is what keeps those modules free of
import cycles (`tests/test_import_graph.py` checks it). The concrete classes stay where they
are: `RealStepRecorder` and `Evaluator` in `reachbench.core.protocol`, `TrainingLog` in
`reachbench.runlog.writer`; `RealEnv` and `AlgorithmLog` say what an algorithm sees of them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Protocol

import gymnasium as gym
import numpy as np

#: One observation of a goal env (`observation`, `achieved_goal`, `desired_goal`), or a batch
#: of them with a leading batch axis, as `Algorithm.predict` receives it.
Observation = dict[str, np.ndarray]


@dataclass
class EpisodeRecord:
    """One real episode, as the recorder logs it to `/episodes`."""

    index: int
    actor: str
    start_step: int
    end_step: int
    length: int
    ret: float
    success: bool
    reached: bool
    final_distance: float
    complete: bool
    grip: np.ndarray
    goal: np.ndarray


@dataclass(frozen=True)
class EvalEpisode:
    """One evaluation goal's episode: where the grip went and where the goal was."""

    goal_index: int
    ret: float
    success: bool
    reached: bool
    final_distance: float
    #: (horizon + 1, 3): the grip after reset, then after every step.
    grip: np.ndarray
    #: (3,): the goal, fixed for the episode.
    goal: np.ndarray


@dataclass(frozen=True)
class EvalResult:
    step: int
    episodes: int
    success_rate: float
    mean_return: float
    mean_final_distance: float
    successes: list[bool]
    #: Section 4.3.4's sparse criterion: the goal was reached at some step (return > -T).
    reached_rate: float
    reached: list[bool]
    #: One per evaluation goal, in goal order.
    trajectories: list[EvalEpisode]


class RealEnv(gym.Wrapper[Observation, np.ndarray, Observation, np.ndarray], ABC):
    """What an algorithm sees of the real env (`Algorithm.env`): a gymnasium goal env whose
    every `step` is a counted real step and raises `reachbench.core.errors.BudgetExhausted` past the
    budget. It is a `gymnasium.Wrapper`, not a structural Protocol, because algorithms hand
    it to code that takes a gym env (stable-baselines3, episode helpers). The harness's one
    implementation is `reachbench.core.protocol.RealStepRecorder`."""

    #: Label of the actor whose episodes are logged; set it before an episode's `reset()`.
    actor: str
    #: Real steps taken so far in this run.
    real_steps: int

    @abstractmethod
    def count_virtual(self, steps: int) -> None:
        """Report `steps` taken in a learned model; they never count as real."""


class AlgorithmLog(Protocol):
    """What an algorithm may write to its run's log (`Algorithm.log`): per-update scalars,
    which the harness stamps with the real-step count. At run time it is
    `reachbench.runlog.writer.TrainingLog`."""

    def losses(self, **values: float) -> None: ...

    def model(self, **values: float) -> None:
        """Dynamics-model training records (training curve, validation error, gate)."""
        ...
