"""Env specs and the envs they build."""

from __future__ import annotations

import contextlib
import io

import gymnasium as gym

# gymnasium-robotics 1.4.2 prints a notice about the Adroit envs to stderr at import; it
# does not concern FetchReach and would break every progress bar. Imported once here, so
# every simulator module below finds it imported.
with contextlib.redirect_stderr(io.StringIO()):
    import gymnasium_robotics  # noqa: F401

from reachbench.envs.env_spec import EnvSpec
from reachbench.envs.registry import SIMULATORS, UPSTREAM_ENV_IDS
from reachbench.envs.task import ReachTask, goal_distance

__all__ = ["EnvSpec", "ReachTask", "goal_distance", "make_env", "upstream_env_id"]


def make_env(spec: EnvSpec) -> gym.Env:
    """A fresh goal env for `spec`, truncated after `spec.horizon` steps."""
    return SIMULATORS[spec.sim](spec.task(), spec.horizon)


def upstream_env_id(spec: EnvSpec) -> str:
    return UPSTREAM_ENV_IDS[spec.sim](spec.task())
