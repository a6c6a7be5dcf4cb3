"""The env spec: which simulator, reward, goal mode and episode length a run uses."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator

from reachbench.envs.task import GoalMode, ReachTask, RewardType


class EnvSpec(BaseModel):
    """`(sim, reward, goal, horizon)`; the paper uses 100-step episodes, gymnasium 50."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    sim: str = "mujoco"
    reward: RewardType = "sparse"
    goal: GoalMode = "random"
    horizon: int = Field(default=50, gt=0, le=10_000)

    @field_validator("sim")
    @classmethod
    def _known_simulator(cls, value: str) -> str:
        from reachbench.envs.registry import SIMULATORS

        if value not in SIMULATORS:
            allowed = ", ".join(sorted(SIMULATORS))
            raise ValueError(f"unknown simulator {value!r}; allowed: {allowed}")
        return value

    def task(self) -> ReachTask:
        return ReachTask(reward=self.reward, goal=self.goal)

    def label(self) -> str:
        return f"{self.sim}/{self.reward}/{self.goal}/h{self.horizon}"
