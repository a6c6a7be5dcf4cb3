"""The project's goal-conditioned TD3 agent: `TD3Learner`, its replay, hindsight
relabelling and exploration, as one piece.

Alg. 2, Alg. 3, virtual training and the model-free row `mf-td3` all hold one of these, so
a comparison between a model-based and a model-free row differs only in where the
experience comes from, never in the TD3 implementation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from pydantic import Field

from reachbench.components.replay import HindsightRelabeler, ReplayBuffer
from reachbench.components.td3_learner import TD3Learner, TD3UpdateRule
from reachbench.envs.task import ReachTask

Obs = dict[str, np.ndarray]


class TD3AgentConfig(TD3UpdateRule):
    """The TD3 actor-critic's replay, exploration and update rate (with the update rule it inherits)."""

    batch_size: int = Field(default=256, gt=0)
    buffer_size: int = Field(default=1_000_000, gt=0)
    action_noise: float = Field(default=0.2, ge=0, description="std of the TD3 actor's Gaussian exploration noise")
    updates_per_step: int = Field(
        default=2, ge=0, description="TD3 updates on real (or, for virtual, model) transitions per step"
    )
    learning_starts: int = Field(default=256, ge=0, description="transitions in TD3's replay before it updates")
    her: bool = Field(default=False, description="hindsight relabelling (future strategy) of replayed transitions")
    n_sampled_goal: int = Field(default=4, gt=0, description="HER: relabelled goals per transition")


class GoalTD3Agent:
    """TD3 on (observation || goal) with its own replay and optional HER.

    :param obs_dim: observation size
    :param goal_dim: goal size
    :param act_dim: action size (actions in [-1, 1])
    :param task: the reach task (its vectorised reward relabels replayed transitions)
    :param config: replay, exploration and update settings
    :param rng: the algorithm's generator (exploration noise and replay sampling draw from it)
    :param device: where TD3's networks run; the replay stays in numpy and its batches
        are moved there by the learner
    """

    def __init__(
        self,
        obs_dim: int,
        goal_dim: int,
        act_dim: int,
        task: ReachTask,
        config: TD3AgentConfig,
        rng: np.random.Generator,
        device: torch.device | str = "cpu",
    ) -> None:
        self.config = config
        self.task = task
        self.act_dim = act_dim
        self.rng = rng
        low = -1.0 if task.reward == "sparse" else -2.0
        self.td3 = TD3Learner(obs_dim, goal_dim, act_dim, config.update_rule(), reward_range=(low, 0.0), device=device)
        self.replay = ReplayBuffer(obs_dim, act_dim, goal_dim, config.buffer_size)
        self.relabel = HindsightRelabeler(config.n_sampled_goal) if config.her else None
        self._losses: list[dict[str, float]] = []

    def state_dict(self) -> dict[str, Any]:
        return {
            "td3": self.td3.state_dict(),
            "replay": self.replay.state_dict(),
            "rng": self.rng.bit_generator.state,
            "losses": list(self._losses),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.td3.load_state_dict(state["td3"])
        self.replay.load_state_dict(state["replay"])
        # In place: an algorithm may share this generator with the agent.
        self.rng.bit_generator.state = state["rng"]
        self._losses = list(state["losses"])

    def act(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Deterministic actions for a batch."""
        return self.td3.act(obs, goal)

    def explore(self, obs: Obs) -> np.ndarray:
        """The actor's action for one observation, plus Gaussian exploration noise."""
        action = self.td3.act(obs["observation"][None], obs["desired_goal"][None])[0]
        action = action + self.config.action_noise * self.rng.standard_normal(self.act_dim)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def store(self, obs: Obs, action: np.ndarray, next_obs: Obs) -> None:
        self.replay.add(
            obs["observation"],
            action,
            next_obs["observation"],
            obs["desired_goal"],
            obs["achieved_goal"],
            next_obs["achieved_goal"],
        )

    def start_episode(self) -> None:
        """Transitions stored from now on belong to a new episode (for hindsight goals)."""
        self.replay.start_episode()

    def refresh_normalizer(self) -> None:
        """Refit the input normaliser on everything in the replay (done between episodes)."""
        if len(self.replay):
            sample = self.replay.gather(np.arange(len(self.replay)))
            self.td3.fit_normalizer(sample["obs"], sample["goal"])

    @property
    def ready(self) -> bool:
        """Whether the replay holds enough transitions to update from."""
        return len(self.replay) >= max(1, self.config.learning_starts)

    def sample(self) -> dict[str, np.ndarray]:
        """A replayed (and, with HER, relabelled) batch with its rewards."""
        return self.replay.sample(self.config.batch_size, self.rng, self.task.compute_reward, self.relabel)

    def update(self, batch: dict[str, np.ndarray]) -> None:
        self._losses.append(self.td3.update(batch))

    def flush_losses(self, write: Callable[..., None]) -> None:
        """Write the mean of the losses since the last flush (one record per episode)."""
        if self._losses:
            keys = {k for losses in self._losses for k in losses}
            write(
                **{k: float(np.mean([record[k] for record in self._losses if k in record])) for k in keys},
                updates=float(self.td3.updates),
            )
            self._losses = []


def explore_episode(
    env: gym.Env,
    agent: GoalTD3Agent,
    horizon: int,
    on_transition: Callable[[Obs, np.ndarray, Obs], None],
) -> None:
    """One episode of the TD3 actor with exploration noise in `env`, for its full length;
    `on_transition(obs, action, next_obs)` runs after every step (store, update)."""
    obs, _ = env.reset()
    for _ in range(horizon):
        action = agent.explore(obs)
        next_obs, _, terminated, truncated, _ = env.step(action)
        on_transition(obs, action, next_obs)
        obs = next_obs
        if terminated or truncated:
            return
