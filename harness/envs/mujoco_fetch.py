"""FetchReach on MuJoCo: gymnasium-robotics' FetchReach-v4 with its task delegated to ReachTask."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv

from harness.envs.task import ReachTask



class TaskFetchReachEnv(MujocoFetchReachEnv):
    """FetchReach-v4 physics and observations; goals, reward and success from a ReachTask."""

    def __init__(self, task: ReachTask, **kwargs: Any) -> None:
        # Set before the base constructor: it samples a first goal.
        self.task = task
        super().__init__(reward_type=task.reward, **kwargs)

    def _sample_goal(self) -> np.ndarray:
        return self.task.sample_goal(self.np_random, self.initial_gripper_xpos[:3])

    def compute_reward(self, achieved_goal: Any, goal: Any, info: Any) -> np.ndarray:
        return self.task.compute_reward(achieved_goal, goal, info)

    def _is_success(self, achieved_goal: Any, desired_goal: Any) -> np.ndarray:
        return self.task.is_success(achieved_goal, desired_goal)


def build_mujoco(task: ReachTask, horizon: int) -> gym.Env:
    return gym.wrappers.TimeLimit(TaskFetchReachEnv(task), max_episode_steps=horizon)
