"""Gymnasium ids for every env variant: `import reachbench` registers them.

One id per (simulator, reward, goal mode), named after gymnasium-robotics' ids:

    reachbench/FetchReach[Bullet][Dense][FixedGoal]-v0

MuJoCo is the default simulator (no infix), `Bullet` is the PyBullet port, `Dense` the
negative-distance reward, `FixedGoal` the paper's goal on the table under the gripper
(section 4.2). The episode length is gymnasium's `max_episode_steps` (50, as upstream's
FetchReach-v4); `gym.make(env_id, max_episode_steps=100)` gives the paper's 100 steps.
The entry points take plain strings (`reward`, `goal`), so an id's spec serialises to JSON
and `gym.make(env_id, goal="fixed")` works as it does for upstream's `reward_type`.
"""

from __future__ import annotations

import gymnasium as gym

from reachbench.envs.task import GoalMode, RewardType

NAMESPACE = "reachbench"
DEFAULT_EPISODE_STEPS = 50
_SIM_INFIX = {"mujoco": "", "pybullet": "Bullet"}
# Strings: gymnasium imports the simulator only when an id is made.
_ENTRY_POINTS = {"mujoco": "reachbench.envs.gym_envs:make_mujoco", "pybullet": "reachbench.envs.gym_envs:make_pybullet"}


def env_id(sim: str, reward: RewardType, goal: GoalMode) -> str:
    """The registered id of one variant, e.g. ('pybullet', 'dense', 'random') ->
    'reachbench/FetchReachBulletDense-v0'."""
    dense = "Dense" if reward == "dense" else ""
    fixed = "FixedGoal" if goal == "fixed" else ""
    return f"{NAMESPACE}/FetchReach{_SIM_INFIX[sim]}{dense}{fixed}-v0"


def variants() -> list[tuple[str, RewardType, GoalMode]]:
    rewards: tuple[RewardType, ...] = ("sparse", "dense")
    goals: tuple[GoalMode, ...] = ("random", "fixed")
    return [(sim, reward, goal) for sim in _SIM_INFIX for reward in rewards for goal in goals]


def registered_ids() -> list[str]:
    return [env_id(*variant) for variant in variants()]


def register_all() -> None:
    """Register every variant that is not registered yet: a second call (a reload, a
    second import path) changes nothing and warns about nothing."""
    for sim, reward, goal in variants():
        variant_id = env_id(sim, reward, goal)
        if variant_id in gym.registry:
            continue
        gym.register(
            id=variant_id,
            entry_point=_ENTRY_POINTS[sim],
            kwargs={"reward": reward, "goal": goal},
            max_episode_steps=DEFAULT_EPISODE_STEPS,
        )
