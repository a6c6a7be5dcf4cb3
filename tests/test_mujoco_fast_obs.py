"""TaskFetchReachEnv's ids-resolved-once step is bit-identical to upstream FetchReach-v4's path."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv
from gymnasium_robotics.utils import mujoco_utils

from harness.envs import ReachTask
from harness.envs.mujoco_fetch import TaskFetchReachEnv, UpstreamTaskFetchReachEnv

HORIZON, STEPS = 50, 300


def rollout(env: gym.Env, seed: int, actions: np.ndarray) -> list:
    """Every reset and step result; new episodes after truncation, one mid-episode reseed."""
    records = [env.reset(seed=seed)]
    for t, action in enumerate(actions):
        result = env.step(action)
        records.append(result)
        if result[2] or result[3]:
            records.append(env.reset())
        elif t == 123:  # a seeded reset inside an episode
            records.append(env.reset(seed=seed + 100))
    return records


def assert_identical(fast: list, reference: list) -> None:
    # Compared only after both rollouts: a returned array aliasing the simulator's state would
    # have changed by now and show up here.
    assert len(fast) == len(reference)
    for a, b in zip(fast, reference):
        assert len(a) == len(b)
        obs_a, obs_b = a[0], b[0]
        assert obs_a.keys() == obs_b.keys() == {"observation", "achieved_goal", "desired_goal"}
        for key in obs_a:
            assert obs_a[key].dtype == obs_b[key].dtype and np.array_equal(obs_a[key], obs_b[key]), key
        info_a, info_b = a[-1], b[-1]
        assert info_a.keys() == info_b.keys()
        for key in info_a:
            assert np.asarray(info_a[key]).dtype == np.asarray(info_b[key]).dtype
            assert np.array_equal(info_a[key], info_b[key]), key
        if len(a) == 5:  # a step: reward, terminated, truncated
            assert type(a[1]) is type(b[1]) and np.array_equal(a[1], b[1])
            assert (a[2], a[3]) == (b[2], b[3])


def random_actions(seed: int) -> list[np.ndarray]:
    # Beyond the action bounds (clipped), float32 and float64 both.
    actions = np.random.default_rng(seed).uniform(-1.3, 1.3, size=(STEPS, 4))
    return [a.astype(np.float32) if i % 2 else a for i, a in enumerate(actions)]


@pytest.mark.parametrize(
    "seed, task",
    [(0, ReachTask()), (1, ReachTask(reward="dense")), (2, ReachTask(goal="fixed"))],
    ids=["sparse", "dense", "fixed-goal"],
)
def test_fast_step_is_bit_identical_to_the_upstream_path(seed, task):
    actions = random_actions(seed)
    fast = rollout(gym.wrappers.TimeLimit(TaskFetchReachEnv(task), HORIZON), seed, actions)
    reference = rollout(gym.wrappers.TimeLimit(UpstreamTaskFetchReachEnv(task), HORIZON), seed, actions)
    # Truncations after steps 50 and 100, the reseed at 124, then 174, 224 and 274.
    assert sum(r[3] for r in fast if len(r) == 5) == 5
    assert_identical(fast, reference)
    if task == ReachTask():  # the default task is FetchReach-v4's own, down to its goals
        upstream = rollout(gym.wrappers.TimeLimit(MujocoFetchReachEnv(), HORIZON), seed, actions)
        assert_identical(fast, upstream)


def test_fast_step_looks_nothing_up_by_name(monkeypatch):
    env = gym.wrappers.TimeLimit(TaskFetchReachEnv(ReachTask()), HORIZON)
    env.reset(seed=0)

    def forbidden(*args, **kwargs):
        raise AssertionError("a by-name lookup on the fast path")

    for name in ("robot_get_obs", "get_joint_qpos", "get_joint_qvel", "set_joint_qpos", "get_site_xpos",
                 "get_site_xvelp", "mocap_set_action", "reset_mocap2body_xpos", "ctrl_set_action"):
        monkeypatch.setattr(mujoco_utils, name, forbidden)
    monkeypatch.setattr(mujoco_utils.mujoco, "mj_name2id", forbidden)
    for action in random_actions(0)[:60]:  # through a truncation and its reset
        *_, truncated, _ = env.step(action)
        if truncated:
            env.reset()
