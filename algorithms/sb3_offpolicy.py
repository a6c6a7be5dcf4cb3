"""DDPG and TD3 from stable-baselines3, each with or without HER.

`MultiInputPolicy` concatenates observation and goal, i.e. a UVFA (the paper's section 3.2).
`normalize: true` puts SB3's `VecNormalize` around the env, as rl-baselines3-zoo's
FetchReach entries do: the replay buffer keeps the original observations and normalises
each sampled batch with the running statistics, and HER computes its rewards on the
original goals (SB3's `_store_transition` and `HerReplayBuffer._get_virtual_samples`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np
from pydantic import Field
from stable_baselines3 import DDPG as SB3DDPG
from stable_baselines3 import TD3 as SB3TD3
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from harness.algorithm import Algorithm, Observation
from harness.devices import DeviceConfig, resolve
from harness.errors import ReachbenchError

#: What `VecNormalize` normalises: the whole goal-env observation, as the zoo's default
#: `norm_obs_keys` (every key of the Dict space) does.
NORM_OBS_KEYS = ["observation", "achieved_goal", "desired_goal"]
#: The zoo passes no clip, so VecNormalize's default bound on a normalised value holds.
CLIP_OBS = 10.0
#: The files `save` writes: SB3's model and, beside it, the normaliser's statistics.
MODEL_FILE = "model.zip"
STATS_FILE = "vecnormalize.pkl"


class OffPolicyConfig(DeviceConfig):
    # Added after SB3 runs were logged: at its default the run ids of before hold.
    added_fields: ClassVar[tuple[str, ...]] = ("normalize",)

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
    normalize: bool = Field(
        default=False,
        description="normalise observation and goals with SB3's VecNormalize (running mean/std, clipped at 10; rewards unscaled)",
    )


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
            env=self._sb3_env(),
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

    def _sb3_env(self) -> gym.Env | VecNormalize:
        """The env SB3 trains on. Without `normalize` it is the harness's env, which SB3
        wraps itself (Monitor, DummyVecEnv); with it, the same wrapping under VecNormalize."""
        if not self.config.normalize:
            return self.env
        env = self.env
        return VecNormalize(
            DummyVecEnv([lambda: Monitor(env)]),
            norm_obs=True,
            norm_reward=False,
            norm_obs_keys=list(NORM_OBS_KEYS),
            clip_obs=CLIP_OBS,
            gamma=self.config.gamma,
        )

    @property
    def normalizer(self) -> VecNormalize | None:
        return self.model.get_vec_normalize_env()

    def _buffer_size(self) -> int:
        """`buffer_size`, but no more than the run can fill: SB3 allocates its buffer up front,
        and a buffer that never wraps samples the same transitions whatever its capacity."""
        budget = getattr(self.env, "budget_steps", None)
        return min(self.config.buffer_size, budget + 1) if budget else self.config.buffer_size

    def train(self, total_steps: int) -> None:
        self.model.learn(total_timesteps=total_steps, callback=_LossRecorder(self.log.losses), log_interval=None)

    def predict(self, observation: Observation) -> np.ndarray:
        normalizer = self.normalizer
        if normalizer is not None:
            # The training statistics, read only: evaluating must not move them.
            observation = normalizer.normalize_obs(observation)
        actions, _ = self.model.predict(observation, deterministic=True)
        return actions

    def save(self, directory: Path) -> None:
        """Write the policy and, with `normalize`, the statistics it was trained under:
        without them a saved policy sees other inputs than the run's."""
        directory.mkdir(parents=True, exist_ok=True)
        self.model.save(directory / MODEL_FILE)
        if self.normalizer is not None:
            self.normalizer.save(str(directory / STATS_FILE))

    def load(self, directory: Path) -> None:
        """Take the networks and statistics that `save` wrote, in place of this object's."""
        stats = directory / STATS_FILE
        normalizer = self.normalizer
        if (normalizer is not None) != stats.exists():
            raise ReachbenchError(
                f"{directory}: params.normalize is {normalizer is not None}, but {STATS_FILE} is "
                f"{'missing' if normalizer is not None else 'there'}; load a policy saved with the same normalize"
            )
        self.model.set_parameters(str(directory / MODEL_FILE), device=self.model.device)
        if normalizer is not None:
            self.model.set_env(VecNormalize.load(str(stats), normalizer.venv))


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
