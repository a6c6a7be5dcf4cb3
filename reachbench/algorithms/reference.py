"""Reference rows that do not learn: a proportional controller (upper bound) and random actions (floor)."""

from __future__ import annotations

import os
import signal
import sys
from typing import Any, Literal

import numpy as np
from pydantic import Field

from reachbench.core.algorithm import Algorithm, AlgorithmConfig, Observation


class _NonLearning(Algorithm):
    """Acts with `predict` in the real env until the budget is spent."""

    def train(self, total_steps: int) -> None:
        while self.env.real_steps < total_steps:
            self.safe_point()
            obs, _ = self.env.reset()
            while self.env.real_steps < total_steps:
                action = self.predict({k: v[None] for k, v in obs.items()})[0]
                obs, _, terminated, truncated, _ = self.env.step(action)
                if terminated or truncated:
                    break

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        pass


class OracleConfig(AlgorithmConfig):
    gain: float = Field(default=10.0, gt=0, description="action = clip(gain * (goal - grip))")


class Oracle(_NonLearning):
    """Proportional controller toward the goal: knows the task, learns nothing."""

    Config = OracleConfig
    default_actor = "oracle"

    def predict(self, observation: Observation) -> np.ndarray:
        delta = observation["desired_goal"] - observation["achieved_goal"]
        actions = np.zeros((delta.shape[0], 4), dtype=np.float32)
        actions[:, :3] = np.clip(self.config.gain * delta, -1.0, 1.0)
        return actions


class RandomConfig(AlgorithmConfig):
    fail_after_steps: int | None = Field(
        default=None,
        ge=0,
        description="fault injection: fail after this many real steps (tests failure isolation)",
    )
    fail_how: Literal["raise", "exit", "kill"] = Field(
        default="raise",
        description="how the injected fault fails: raise an exception, call sys.exit, or SIGKILL the own process",
    )


class RandomAgent(_NonLearning):
    """Uniform random actions, seeded by the run seed."""

    Config = RandomConfig
    default_actor = "random"

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self._rng = np.random.default_rng(self.seed)

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self._rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._rng.bit_generator.state = state["rng"]

    def predict(self, observation: Observation) -> np.ndarray:
        batch = observation["observation"].shape[0]
        if self.config.fail_after_steps is not None and self.env.real_steps >= self.config.fail_after_steps:
            self._fail()
        return self._rng.uniform(-1.0, 1.0, size=(batch, 4)).astype(np.float32)

    def _fail(self) -> None:
        if self.config.fail_how == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        if self.config.fail_how == "exit":
            sys.exit(f"fault injected after {self.env.real_steps} real steps (fail_after_steps, exit)")
        raise RuntimeError(f"fault injected after {self.env.real_steps} real steps (fail_after_steps)")
