"""The state of a built env that the rest of a run depends on, as plain data.

Beside the goal, the env's generator and the time limit's step count, that is the
simulator's state: MuJoCo's integration state (which includes the constraint solver's warm
start, carried across resets, so that the first steps after a reset are bit-for-bit those
of the run never interrupted) or the PyBullet arm's joint positions and velocities (the
port is kinematic: they are all of its state).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from reachbench.core.errors import ReachbenchError


def _time_limit(env: gym.Env) -> gym.wrappers.TimeLimit | None:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            return env
        env = env.env
    return None


def capture_env(env: gym.Env) -> dict[str, Any]:
    base = env.unwrapped
    limit = _time_limit(env)
    state: dict[str, Any] = {
        "np_random": base.np_random.bit_generator.state,
        "goal": np.array(base.goal, copy=True),
        "elapsed_steps": getattr(limit, "_elapsed_steps", None),
    }
    if hasattr(base, "data") and hasattr(base, "model"):
        import mujoco

        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.empty(mujoco.mj_stateSize(base.model, spec))
        mujoco.mj_getState(base.model, base.data, physics, spec)
        state["mujoco"] = physics
    elif hasattr(base, "_client") and hasattr(base, "_joints"):
        joints = base._client.getJointStates(base._robot, base._joints)
        state["bullet_joints"] = np.array([[joint[0], joint[1]] for joint in joints], dtype=np.float64)
    else:
        raise ReachbenchError(
            f"{type(base).__name__}: no known way to snapshot this simulator's state (MuJoCo and PyBullet envs only)"
        )
    return state


def restore_env(env: gym.Env, state: dict[str, Any]) -> None:
    base = env.unwrapped
    base.np_random.bit_generator.state = state["np_random"]
    base.goal = np.array(state["goal"], copy=True)
    limit = _time_limit(env)
    if limit is not None:
        limit._elapsed_steps = state["elapsed_steps"]
    if "mujoco" in state:
        import mujoco

        mujoco.mj_setState(base.model, base.data, np.asarray(state["mujoco"]), mujoco.mjtState.mjSTATE_INTEGRATION)
        # The derived quantities (positions of sites and bodies) the next action reads.
        mujoco.mj_forward(base.model, base.data)
    else:
        for joint, (position, velocity) in zip(base._joints, state["bullet_joints"]):
            base._client.resetJointState(base._robot, joint, float(position), float(velocity))
