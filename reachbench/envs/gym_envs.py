"""The envs behind the gymnasium ids of `reachbench.envs.gym_ids`: imported only by `gym.make`,
so that registering the ids (at `import reachbench`) loads no simulator."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from reachbench.envs.mujoco_fetch import TaskFetchReachEnv
from reachbench.envs.task import GoalMode, ReachTask, RewardType


class FloatRewardFetchReachEnv(TaskFetchReachEnv):
    """Steps return a Python float reward, as gymnasium's API (and SB3's env checker) asks;
    FetchReach-v4 returns the vectorised reward's numpy float32 scalar."""

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = super().step(action)
        return observation, float(reward), terminated, truncated, info


def make_mujoco(reward: RewardType = "sparse", goal: GoalMode = "random", **kwargs: Any) -> gym.Env:
    """Entry point of the MuJoCo ids: FetchReach-v4's physics with the ReachTask's goals."""
    return FloatRewardFetchReachEnv(ReachTask(reward=reward, goal=goal), **kwargs)


def make_pybullet(reward: RewardType = "sparse", goal: GoalMode = "random", **kwargs: Any) -> gym.Env:
    """Entry point of the PyBullet ids: the headless port (its steps already return floats)."""
    from reachbench.envs.pybullet_fetch import BulletFetchReachEnv

    return BulletFetchReachEnv(ReachTask(reward=reward, goal=goal), **kwargs)
