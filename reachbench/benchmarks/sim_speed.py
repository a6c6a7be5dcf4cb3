"""Env steps per second with random actions: the PyBullet port against FetchReach-v4.

Both envs are built from the same spec but for `sim`, stepped with the same seeded
random actions in one process (one core), resetting on truncation as training does.
Construction is timed apart from stepping.
"""

from __future__ import annotations

import time

import numpy as np

from reachbench.benchmarks.common import Row
from reachbench.envs import EnvSpec, make_env

STEPS = 2000


def _steps_per_second(sim: str) -> tuple[float, float]:
    started = time.perf_counter()
    env = make_env(EnvSpec(sim=sim))
    build_seconds = time.perf_counter() - started
    actions = np.random.default_rng(0).uniform(-1, 1, size=(STEPS, 4))
    env.reset(seed=0)
    started = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    rate = STEPS / (time.perf_counter() - started)
    env.close()
    return rate, build_seconds


def run() -> list[Row]:
    mujoco, mujoco_build = _steps_per_second("mujoco")
    pybullet, pybullet_build = _steps_per_second("pybullet")
    return [
        Row("sim_speed", "mujoco FetchReach-v4", mujoco, "steps/s", f"{STEPS} random steps"),
        Row("sim_speed", "pybullet port", pybullet, "steps/s", f"{STEPS} random steps"),
        Row("sim_speed", "ratio pybullet/mujoco", pybullet / mujoco, "x"),
        Row("sim_speed", "mujoco env build", mujoco_build, "s"),
        Row("sim_speed", "pybullet env build", pybullet_build, "s", "URDF generated and loaded"),
    ]
