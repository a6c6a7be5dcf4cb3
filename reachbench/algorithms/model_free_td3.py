"""Model-free TD3 (optionally with HER) on the project's own learner: the model-free row of
every comparison with Alg. 2 or Alg. 3.

It is the TD3 half of Alg. 2 with the model taken away: the same `GoalTD3Agent` (network
sizes, exploration noise, input normaliser, target clipping, updates per step, replay and
HER), the same episode loop, and only its own real transitions. SB3's `td3` and `ddpg`
stay the external reference (Fig. 2, Fig. 3, the baselines).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from reachbench.components.env_info import episode_limit
from reachbench.components.td3_agent import GoalTD3Agent, Obs, TD3AgentConfig, explore_episode
from reachbench.core.algorithm import Algorithm, AlgorithmConfig, Observation
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.envs.task import ReachTask


class ModelFreeTD3Config(DeviceConfig, TD3AgentConfig):
    """TD3's update rule, replay and exploration, with the defaults Alg. 2 and 3 use."""


class ModelFreeTD3(Algorithm):
    """TD3 actor episodes with exploration noise; after every real step, `updates_per_step`
    TD3 updates on replayed (relabelled, with HER) real transitions; the normaliser is
    refit between episodes."""

    Config: ClassVar[type[AlgorithmConfig]] = ModelFreeTD3Config
    default_actor = "td3"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        task: ReachTask = self.env.unwrapped.task
        space = self.env.observation_space
        self.horizon = episode_limit(self.env)
        self.agent = GoalTD3Agent(
            space["observation"].shape[0],
            space["desired_goal"].shape[0],
            self.env.action_space.shape[0],
            task,
            self.config,
            np.random.default_rng(self.seed),
            device=resolve(self.config.device),
        )

    def _learn_from(self, obs: Obs, action: np.ndarray, next_obs: Obs) -> None:
        self.agent.store(obs, action, next_obs)
        if self.agent.ready:
            for _ in range(self.config.updates_per_step):
                self.agent.update(self.agent.sample())

    def state_dict(self) -> dict[str, Any]:
        return {"agent": self.agent.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["agent"])

    def train(self, total_steps: int) -> None:
        while True:
            self.safe_point()  # every episode starts alike: the agent's state is the whole loop state
            self.agent.refresh_normalizer()
            self.agent.start_episode()
            try:
                explore_episode(self.env, self.agent, self.horizon, self._learn_from)
            finally:
                self.agent.flush_losses(self.log.losses)

    def predict(self, observation: Observation) -> np.ndarray:
        return self.agent.act(observation["observation"], observation["desired_goal"])
