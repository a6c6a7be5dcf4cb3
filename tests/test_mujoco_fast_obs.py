"""TaskFetchReachEnv's ids-resolved-once step is bit-identical to upstream FetchReach-v4's path,
and its envs share one MjModel per process (each with its own MjData) unless they render."""

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv
from gymnasium_robotics.utils import mujoco_utils

from reachbench.envs import ReachTask
from reachbench.envs.mujoco_fetch import TaskFetchReachEnv, UpstreamTaskFetchReachEnv, _shared_model

HORIZON, STEPS = 50, 300


def records(env: gym.Env, seed: int, actions: np.ndarray):
    """Every reset and step result, one at a time; new episodes after truncation, one mid-episode reseed."""
    yield env.reset(seed=seed)
    for t, action in enumerate(actions):
        result = env.step(action)
        yield result
        if result[2] or result[3]:
            yield env.reset()
        elif t == 123:  # a seeded reset inside an episode
            yield env.reset(seed=seed + 100)


def rollout(env: gym.Env, seed: int, actions: np.ndarray) -> list:
    return list(records(env, seed, actions))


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


@pytest.mark.slow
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

    for name in (
        "robot_get_obs",
        "get_joint_qpos",
        "get_joint_qvel",
        "set_joint_qpos",
        "get_site_xpos",
        "get_site_xvelp",
        "mocap_set_action",
        "reset_mocap2body_xpos",
        "ctrl_set_action",
    ):
        monkeypatch.setattr(mujoco_utils, name, forbidden)
    monkeypatch.setattr(mujoco_utils.mujoco, "mj_name2id", forbidden)
    for action in random_actions(0)[:60]:  # through a truncation and its reset
        *_, truncated, _ = env.step(action)
        if truncated:
            env.reset()


@pytest.mark.slow
def test_envs_share_one_model_and_step_their_own_data():
    task = ReachTask(reward="dense")
    a, b = TaskFetchReachEnv(task), TaskFetchReachEnv(task)
    assert a.model is b.model is _shared_model(a.fullpath)
    assert a.data is not b.data and a.mujoco_renderer.data is a.data and b.mujoco_renderer.data is b.data
    assert a.initial_qpos is not b.initial_qpos and a.initial_qvel is not b.initial_qvel
    # Interleaved, record by record (a step of one env between every two of the other's), with
    # different seeds and actions: each must be exactly what the unshared upstream path gives alone.
    seeds = (3, 4)
    actions = (random_actions(3), random_actions(4))
    runs: tuple[list, list] = ([], [])
    streams = [records(gym.wrappers.TimeLimit(env, HORIZON), s, act) for env, s, act in zip((a, b), seeds, actions)]
    for pair in zip(*streams, strict=True):
        for run, record in zip(runs, pair):
            run.append(record)
    for run, seed, act in zip(runs, seeds, actions):
        assert_identical(run, rollout(gym.wrappers.TimeLimit(UpstreamTaskFetchReachEnv(task), HORIZON), seed, act))
        # ... and what a shared env stepped alone gives.
        assert_identical(run, rollout(gym.wrappers.TimeLimit(TaskFetchReachEnv(task), HORIZON), seed, act))
    assert not np.array_equal(runs[0][-1][0]["observation"], runs[1][-1][0]["observation"])


def test_an_env_that_renders_has_a_model_of_its_own():
    shared = TaskFetchReachEnv(ReachTask())
    rendering = TaskFetchReachEnv(ReachTask(), render_mode="rgb_array")
    other = TaskFetchReachEnv(ReachTask(), render_mode="rgb_array")
    assert rendering.model is not shared.model and other.model is not rendering.model
    assert rendering.mujoco_renderer.model is rendering.model
    # Its target marker (upstream's _render_callback writes it into the model) stays its own.
    site_pos = shared.model.site_pos.copy()
    rendering.reset(seed=5)
    rendering._render_callback()
    assert not np.array_equal(rendering.model.site_pos, site_pos)
    assert np.array_equal(shared.model.site_pos, site_pos) and np.array_equal(other.model.site_pos, site_pos)
    # And it steps as upstream does.
    actions = random_actions(5)
    assert_identical(
        rollout(gym.wrappers.TimeLimit(rendering, HORIZON), 5, actions),
        rollout(gym.wrappers.TimeLimit(UpstreamTaskFetchReachEnv(ReachTask()), HORIZON), 5, actions),
    )


_RSS_SCRIPT = """
import sys
from reachbench.envs import ReachTask
from reachbench.envs.mujoco_fetch import TaskFetchReachEnv, UpstreamTaskFetchReachEnv

def rss_mb():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS:")) / 1024

cls = {"shared": TaskFetchReachEnv, "unshared": UpstreamTaskFetchReachEnv}[sys.argv[1]]
start = rss_mb()
envs = [cls(ReachTask())]
first = rss_mb()
envs += [cls(ReachTask()) for _ in range(20)]
for seed, env in enumerate(envs):
    env.reset(seed=seed)
print(start, first, rss_mb())
"""


def _rss(kind: str) -> tuple[float, float]:
    """RSS (MB) that the first env and the 20 after it add to a fresh process."""
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run(
        [sys.executable, "-c", _RSS_SCRIPT, kind], cwd=root, env=env, capture_output=True, text=True, check=True, timeout=300
    ).stdout
    start, first, last = map(float, out.split()[-3:])
    return first - start, last - first


@pytest.mark.slow
def test_twenty_more_envs_cost_far_less_memory_than_twenty_models():
    shared_first, shared_20 = _rss("shared")
    unshared_first, unshared_20 = _rss("unshared")
    print(
        f"\nRSS: first env + 20 more: shared {shared_first:.1f} + {shared_20:.1f} MB "
        f"(21 envs {shared_first + shared_20:.1f} MB); unshared {unshared_first:.1f} + {unshared_20:.1f} MB "
        f"(21 envs {unshared_first + unshared_20:.1f} MB)"
    )
    assert shared_20 < 100
    assert shared_20 < unshared_20 / 2
