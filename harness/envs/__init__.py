"""Env specs and the envs they build."""

from __future__ import annotations

import gymnasium as gym

from harness.envs.registry import SIMULATORS, UPSTREAM_ENV_IDS
from harness.envs.spec import EnvSpec
from harness.envs.task import ReachTask, goal_distance

__all__ = ["EnvSpec", "ReachTask", "goal_distance", "make_env", "upstream_env_id"]


def make_env(spec: EnvSpec) -> gym.Env:
    """A fresh goal env for `spec`, truncated after `spec.horizon` steps."""
    return SIMULATORS[spec.sim](spec.task(), spec.horizon)


def upstream_env_id(spec: EnvSpec) -> str:
    return UPSTREAM_ENV_IDS[spec.sim](spec.task())
