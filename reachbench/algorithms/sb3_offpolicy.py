"""DDPG and TD3 from stable-baselines3, each with or without HER.

`MultiInputPolicy` concatenates observation and goal, i.e. a UVFA (the paper's section 3.2).
`normalize: true` puts SB3's `VecNormalize` around the env, as rl-baselines3-zoo's
FetchReach entries do: the replay buffer keeps the original observations and normalises
each sampled batch with the running statistics, and HER computes its rewards on the
original goals (SB3's `_store_transition` and `HerReplayBuffer._get_virtual_samples`).
"""

from __future__ import annotations

import copy
import io
from collections.abc import Callable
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
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from reachbench.core.algorithm import Algorithm, Observation
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.core.errors import ReachbenchError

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


# The learn loop's position, which `save` holds beside the (unchanging) hyperparameters.
_LOOP_ATTRIBUTES = (
    "num_timesteps",
    "_episode_num",
    "_n_updates",
    "_last_obs",
    "_last_original_obs",
    "_last_episode_starts",
    "_current_progress_remaining",
    "ep_info_buffer",
    "ep_success_buffer",
    "action_noise",
)
# What `learn(reset_num_timesteps=False)` recomputes at its start and a resumed run puts back.
_PROGRESS_ATTRIBUTES = ("_num_timesteps_at_start", "_total_timesteps", "start_time")
_MONITOR_ATTRIBUTES = ("needs_reset", "rewards", "episode_returns", "episode_lengths", "episode_times", "total_steps")
_VEC_NORMALIZE_ATTRIBUTES = ("obs_rms", "ret_rms", "returns", "old_obs", "old_reward")


class _LossRecorder(BaseCallback):
    """Copies SB3's latest train/* values into the run log once per episode; at the start
    of each rollout that starts an episode, offers the harness a safe point."""

    def __init__(self, write: Any, safe_point: Callable[[], None] = lambda: None, restore: dict[str, Any] | None = None) -> None:
        super().__init__()
        self._write = write
        self._safe_point = safe_point
        self._restore = restore or {}

    def _on_training_start(self) -> None:
        for name, value in self._restore.items():
            setattr(self.model, name, value)

    def _on_rollout_start(self) -> None:
        # Between rollouts the previous step is stored and trained on; at an episode's
        # start the env has just been reset, so nothing is left half done.
        if self.model._last_episode_starts.all():
            self._safe_point()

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
        restore = getattr(self, "_resumed_progress", None)
        # Resumed: SB3 counts the remaining steps on from num_timesteps and keeps `_last_obs`.
        self.model.learn(
            total_timesteps=total_steps - (self.model.num_timesteps if restore else 0),
            callback=_LossRecorder(self.log.losses, self.safe_point, restore),
            log_interval=None,
            reset_num_timesteps=restore is None,
        )

    # ---- snapshots: SB3's own files for the model and its replay, plus what they leave out ----
    def _innermost_vec_env(self) -> VecEnv:
        venv: VecEnv = self.model.get_env()
        while not hasattr(venv, "envs"):
            venv = venv.venv  # VecEnvWrapper, e.g. VecNormalize
        return venv

    def _monitor(self) -> Monitor:
        monitor = self._innermost_vec_env().envs[0]
        assert isinstance(monitor, Monitor), f"expected SB3's Monitor around the env, found {type(monitor).__name__}"
        return monitor

    def state_dict(self) -> dict[str, Any]:
        model, replay = io.BytesIO(), io.BytesIO()
        self.model.save(model)
        self.model.save_replay_buffer(replay)
        vec_normalize = self.model.get_vec_normalize_env()
        return {
            "model": model.getvalue(),
            "replay": replay.getvalue(),
            "progress": {name: getattr(self.model, name) for name in _PROGRESS_ATTRIBUTES},
            # learning_starts' random actions draw from the action space's own generator.
            "spaces": [space.np_random.bit_generator.state for space in (self.model.action_space, self.model.observation_space)],
            "monitor": {name: copy.deepcopy(getattr(self._monitor(), name)) for name in _MONITOR_ATTRIBUTES},
            "logger": (dict(self.model.logger.name_to_value), dict(self.model.logger.name_to_count)),
            "vec_normalize": None
            if vec_normalize is None
            else {name: copy.deepcopy(getattr(vec_normalize, name)) for name in _VEC_NORMALIZE_ATTRIBUTES},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        model = self.model
        data, params, _ = load_from_zip_file(io.BytesIO(state["model"]), device=model.device)
        for name in _LOOP_ATTRIBUTES:
            setattr(model, name, data[name])
        model.set_parameters(params, exact_match=True, device=model.device)
        # The run goes on in the same episode order: no trajectory is cut at the load.
        model.load_replay_buffer(io.BytesIO(state["replay"]), truncate_last_traj=False)
        for space, rng_state in zip((model.action_space, model.observation_space), state["spaces"], strict=True):
            space.np_random.bit_generator.state = rng_state
        for name, value in state["monitor"].items():
            setattr(self._monitor(), name, value)
        model.logger.name_to_value.update(state["logger"][0])
        model.logger.name_to_count.update(state["logger"][1])
        vec_normalize = model.get_vec_normalize_env()
        if (vec_normalize is None) != (state["vec_normalize"] is None):
            raise ReachbenchError(
                f"snapshot key algorithm.vec_normalize is {'missing' if vec_normalize else 'there'}, but params.normalize "
                f"is {vec_normalize is not None}; a snapshot resumes only a run of the same params"
            )
        if vec_normalize is not None:
            for name, value in state["vec_normalize"].items():
                setattr(vec_normalize, name, value)
        # The constructor's seed is for the first reset, which a resumed run does not do again.
        self._innermost_vec_env()._reset_seeds()
        self._resumed_progress = state["progress"]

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
