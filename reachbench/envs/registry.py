"""Simulator backends by name. A new backend adds one entry; callers never change."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from reachbench.envs.gym_ids import env_id
from reachbench.envs.task import ReachTask

Builder = Callable[[ReachTask, int], gym.Env]


def _mujoco(task: ReachTask, horizon: int) -> gym.Env:
    from reachbench.envs.mujoco_fetch import build_mujoco

    return build_mujoco(task, horizon)


def _pybullet(task: ReachTask, horizon: int) -> gym.Env:
    from reachbench.envs.pybullet_fetch import build_pybullet

    return build_pybullet(task, horizon)


SIMULATORS: dict[str, Builder] = {"mujoco": _mujoco, "pybullet": _pybullet}

# What the log records as the env's origin, per simulator.
UPSTREAM_ENV_IDS: dict[str, Callable[[ReachTask], str]] = {
    "mujoco": lambda task: {"sparse": "FetchReach-v4", "dense": "FetchReachDense-v4"}[task.reward],
    # The port's own gymnasium id (reachbench.envs.gym_ids), goal mode included.
    "pybullet": lambda task: env_id("pybullet", task.reward, task.goal),
}
