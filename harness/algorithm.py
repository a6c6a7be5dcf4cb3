"""The contract between the harness and an algorithm.

The harness gives an algorithm: the real env (already wrapped by the harness's
real-step recorder, which counts steps, records episodes and runs evaluations), its
validated config, the run's seed and a training log. The algorithm gives back a training
loop (`train`) and a deterministic, batched policy (`predict`) that the harness evaluates.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

# `Observation` is re-exported: plugins import it from here.
from harness.contract import AlgorithmLog, Observation, RealEnv

__all__ = ["Algorithm", "AlgorithmConfig", "Observation"]


class AlgorithmConfig(BaseModel):
    """Base of every algorithm's typed config: unknown keys are errors, values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Algorithm(ABC):
    """Base class of every algorithm, built-in or plugin.

    Subclasses set `Config` to their `AlgorithmConfig` subclass and implement `train`
    and `predict`. Registration is through the `reachbench.algorithms` entry-point group.

    :param config: the validated config, an instance of `Config`
    :param env: the real env; every step through it is counted as a real step
    :param seed: the run's seed; the harness has already seeded numpy, torch and the env
    :param log: where training losses and other per-update records go
    """

    Config: ClassVar[type[AlgorithmConfig]] = AlgorithmConfig
    #: Label of the actor whose episodes the recorder logs unless the algorithm says otherwise.
    default_actor: ClassVar[str] = "policy"

    def __init__(self, config: Any, env: RealEnv, seed: int, log: AlgorithmLog) -> None:
        self.config = config
        self.env = env
        self.seed = seed
        self.log = log

    @abstractmethod
    def train(self, total_steps: int) -> None:
        """Interact with `self.env` for `total_steps` real steps, learning as it goes.

        The recorder raises `BudgetExhausted` on any step past the budget; the harness
        treats that as the normal end of training.
        """

    @abstractmethod
    def predict(self, observation: Observation) -> np.ndarray:
        """Deterministic actions for a batch: each value of `observation` has a leading
        batch axis; returns an array of shape (batch, action_dim)."""
