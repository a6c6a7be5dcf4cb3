"""A goal env whose physics is a learned dynamics model: where TD3 gathers virtual experience.

Spaces, reward and success test are those of the real task (`ReachTask`); only `step`
differs: the next observation is T_phi's prediction. Episodes start from states drawn
from real data and get goals from the task's own goal distribution.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from reachbench.envs.task import ReachTask

#: One-step prediction in numpy: (observation (D,) or (B, D), action) -> next observation.
Predict = Callable[[np.ndarray, np.ndarray], np.ndarray]


class LearnedModelEnv(gym.Env):
    """FetchReach-shaped goal env stepped by a model.

    :param predict: the model's one-step prediction (numpy)
    :param task: goal sampling, reward and success (the real env's `ReachTask`)
    :param observation_space: the real env's (Dict) observation space
    :param action_space: the real env's action space
    :param start_states: real observations to draw initial states from; read on every
        reset, so it may be a callable returning the current data
    :param initial_grip: centre of the goal distribution (the real env's initial grip)
    :param horizon: steps before truncation
    :param goal_slice: where the achieved goal sits in the observation
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        predict: Predict,
        task: ReachTask,
        observation_space: gym.spaces.Dict,
        action_space: gym.spaces.Box,
        start_states: np.ndarray | Callable[[], np.ndarray],
        initial_grip: np.ndarray,
        horizon: int,
        goal_slice: slice = slice(0, 3),
    ) -> None:
        self.predict = predict
        self.task = task
        self.observation_space = observation_space
        self.action_space = action_space
        self._start_states = start_states
        self.initial_grip = np.asarray(initial_grip, dtype=np.float64)[:3]
        self.horizon = horizon
        self.goal_slice = goal_slice
        self._state: np.ndarray | None = None
        self.goal = np.zeros(3)
        self._t = 0

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any = None) -> np.ndarray:
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def _obs(self) -> dict[str, np.ndarray]:
        assert self._state is not None
        return {
            "observation": self._state.copy(),
            "achieved_goal": self._state[self.goal_slice].copy(),
            "desired_goal": self.goal.copy(),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        states = self._start_states() if callable(self._start_states) else self._start_states
        if len(states) == 0:
            raise ValueError("LearnedModelEnv needs at least one real start state")
        self._state = np.asarray(states[self.np_random.integers(len(states))], dtype=np.float64).copy()
        self.goal = self.task.sample_goal(self.np_random, self.initial_grip)
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._state is None:
            raise RuntimeError("step() before reset()")
        action = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        self._state = np.asarray(self.predict(self._state[None], action[None])[0], dtype=np.float64)
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], self.goal))
        info = {"is_success": float(self.task.is_success(obs["achieved_goal"], self.goal))}
        return obs, reward, False, self._t >= self.horizon, info
