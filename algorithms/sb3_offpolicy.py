"""DDPG and TD3 from stable-baselines3, each with or without HER.

`MultiInputPolicy` concatenates observation and goal, i.e. a UVFA (the paper's section 3.2).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field
from stable_baselines3 import DDPG as SB3DDPG
from stable_baselines3 import TD3 as SB3TD3
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from harness.algorithm import Algorithm, Observation
from harness.devices import DeviceConfig, resolve


class OffPolicyConfig(DeviceConfig):
    her: bool = Field(default=False, description="hindsight relabelling (HerReplayBuffer)")
    n_sampled_goal: int = Field(default=4, gt=0, description="HER: relabelled goals per transition")
    goal_selection_strategy: Literal["future", "final", "episode"] = "future"
    learning_rate: float = Field(default=1e-3, gt=0)
    gamma: float = Field(default=0.95, gt=0, le=1)
    tau: float = Field(default=0.05, gt=0, le=1)
    batch_size: int = Field(default=256, gt=0)
    buffer_size: int = Field(default=1_000_000, gt=0)
    learning_starts: int = Field(default=1000, ge=0, description="random steps before learning (HER needs >= one episode)")
    net_arch: list[int] = Field(default=[256, 256, 256], min_length=1)
    action_noise: float = Field(default=0.1, ge=0, description="std of Gaussian exploration noise")
    train_freq: int = Field(default=1, gt=0, description="env steps between updates")
    gradient_steps: int = Field(default=1, gt=0, description="updates per train call")


class TD3Config(OffPolicyConfig):
    policy_delay: int = Field(default=2, gt=0)
    target_policy_noise: float = Field(default=0.2, ge=0)
    target_noise_clip: float = Field(default=0.5, ge=0)


class _LossRecorder(BaseCallback):
    """Copies SB3's latest train/* values into the run log once per episode."""

    def __init__(self, write: Any) -> None:
        super().__init__()
        self._write = write

    def _on_step(self) -> bool:
        if np.any(self.locals["dones"]):
            values = {
                key.removeprefix("train/"): value
                for key, value in self.model.logger.name_to_value.items()
                if key.startswith("train/") and key != "train/n_updates"
            }
            if values:
                self._write(**values)
        return True


class SB3OffPolicyAlgorithm(Algorithm):
    """Base for algorithms backed by a stable-baselines3 off-policy class (`sb3_class`).

    Subclasses (built-in or plugin) set `sb3_class` and `Config` and may extend
    `sb3_kwargs()`; training, loss logging and batched deterministic prediction are shared.
    """

    sb3_class: ClassVar[type[OffPolicyAlgorithm]]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.model = self.sb3_class(**self.sb3_kwargs())
        # Keep SB3's own console/file logging off; losses go to the run log.
        self.model.set_logger(Logger(folder=None, output_formats=[]))

    def sb3_kwargs(self) -> dict[str, Any]:
        c = self.config
        n_actions = self.env.action_space.shape[0]
        kwargs: dict[str, Any] = dict(
            policy="MultiInputPolicy",
            env=self.env,
            learning_rate=c.learning_rate,
            gamma=c.gamma,
            tau=c.tau,
            batch_size=c.batch_size,
            buffer_size=self._buffer_size(),
            learning_starts=c.learning_starts,
            train_freq=c.train_freq,
            gradient_steps=c.gradient_steps,
            policy_kwargs={"net_arch": list(c.net_arch)},
            action_noise=NormalActionNoise(np.zeros(n_actions), c.action_noise * np.ones(n_actions)),
            seed=self.seed,
            device=resolve(c.device),
            verbose=0,
        )
        if c.her:
            kwargs["replay_buffer_class"] = HerReplayBuffer
            kwargs["replay_buffer_kwargs"] = {
                "n_sampled_goal": c.n_sampled_goal,
                "goal_selection_strategy": c.goal_selection_strategy,
            }
        return kwargs

    def _buffer_size(self) -> int:
        """`buffer_size`, but no more than the run can fill: SB3 allocates its buffer up front,
        and a buffer that never wraps samples the same transitions whatever its capacity."""
        budget = getattr(self.env, "budget_steps", None)
        return min(self.config.buffer_size, budget + 1) if budget else self.config.buffer_size

    def train(self, total_steps: int) -> None:
        self.model.learn(total_timesteps=total_steps, callback=_LossRecorder(self.log.losses), log_interval=None)

    def predict(self, observation: Observation) -> np.ndarray:
        actions, _ = self.model.predict(observation, deterministic=True)
        return actions


class TD3(SB3OffPolicyAlgorithm):
    """Twin Delayed DDPG (Fujimoto et al., 2018); `her: true` adds hindsight replay."""

    Config = TD3Config
    sb3_class = SB3TD3
    default_actor = "td3"

    def sb3_kwargs(self) -> dict[str, Any]:
        c = self.config
        return {
            **super().sb3_kwargs(),
            "policy_delay": c.policy_delay,
            "target_policy_noise": c.target_policy_noise,
            "target_noise_clip": c.target_noise_clip,
        }


class DDPG(SB3OffPolicyAlgorithm):
    """Deep Deterministic Policy Gradient (Lillicrap et al., 2016); `her: true` adds hindsight replay."""

    Config = OffPolicyConfig
    sb3_class = SB3DDPG
    default_actor = "ddpg"
