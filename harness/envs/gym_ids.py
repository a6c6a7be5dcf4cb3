"""Gymnasium ids for every env variant: `import harness` registers them.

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

from typing import Any

import gymnasium as gym

from harness.envs.task import GoalMode, ReachTask, RewardType

NAMESPACE = "reachbench"
DEFAULT_EPISODE_STEPS = 50
_SIM_INFIX = {"mujoco": "", "pybullet": "Bullet"}
_ENTRY_POINTS = {"mujoco": f"{__name__}:make_mujoco", "pybullet": f"{__name__}:make_pybullet"}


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


def make_mujoco(reward: RewardType = "sparse", goal: GoalMode = "random", **kwargs: Any) -> gym.Env:
    """Entry point of the MuJoCo ids: FetchReach-v4's physics with the ReachTask's goals."""
    from harness.envs.mujoco_fetch import TaskFetchReachEnv

    class FloatRewardFetchReachEnv(TaskFetchReachEnv):
        """Steps return a Python float reward, as gymnasium's API (and SB3's env checker)
        asks; FetchReach-v4 returns the vectorised reward's numpy float32 scalar."""

        def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
            observation, reward, terminated, truncated, info = super().step(action)
            return observation, float(reward), terminated, truncated, info

    return FloatRewardFetchReachEnv(ReachTask(reward=reward, goal=goal), **kwargs)


def make_pybullet(reward: RewardType = "sparse", goal: GoalMode = "random", **kwargs: Any) -> gym.Env:
    """Entry point of the PyBullet ids: the headless port."""
    from harness.envs.pybullet_fetch import BulletFetchReachEnv

    return BulletFetchReachEnv(ReachTask(reward=reward, goal=goal), **kwargs)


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
