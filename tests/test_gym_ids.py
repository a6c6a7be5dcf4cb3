"""Every env variant is a gymnasium id after `import reachbench`, and passes both env checkers."""

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import reachbench  # noqa: F401  (registers the ids)
from reachbench.envs.gym_ids import env_id, register_all, registered_ids, variants

EXPECTED_IDS = {
    "reachbench/FetchReach-v0",
    "reachbench/FetchReachDense-v0",
    "reachbench/FetchReachFixedGoal-v0",
    "reachbench/FetchReachDenseFixedGoal-v0",
    "reachbench/FetchReachBullet-v0",
    "reachbench/FetchReachBulletDense-v0",
    "reachbench/FetchReachBulletFixedGoal-v0",
    "reachbench/FetchReachBulletDenseFixedGoal-v0",
}


@pytest.mark.slow
def test_import_harness_registers_every_variant_in_a_fresh_interpreter():
    code = (
        "import gymnasium as gym, reachbench\n"
        "print(sorted(i for i in gym.registry if i.startswith('reachbench/')))\n"
        "env = gym.make('reachbench/FetchReachBullet-v0'); env.reset(seed=0); env.step(env.action_space.sample())\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert eval(proc.stdout) == sorted(EXPECTED_IDS)


def test_ids_cover_simulator_reward_and_goal():
    assert set(registered_ids()) == EXPECTED_IDS and len(variants()) == 8
    assert env_id("pybullet", "dense", "random") == "reachbench/FetchReachBulletDense-v0"


def test_registering_again_changes_nothing_and_warns_nothing():
    before = {i: gym.spec(i) for i in registered_ids()}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        register_all()
    assert all(gym.spec(i) is spec for i, spec in before.items())


@pytest.mark.parametrize("variant", variants(), ids=lambda v: "-".join(v))
def test_each_id_passes_the_checkers_and_steps(variant):
    sim, reward, goal = variant
    env = gym.make(env_id(sim, reward, goal))
    try:
        task = env.unwrapped.task
        assert (task.reward, task.goal) == (reward, goal)
        assert env.spec.max_episode_steps == 50
        gymnasium_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=False)  # its GoalEnv checks call compute_reward, which wrappers do not forward
        obs, _ = env.reset(seed=3)
        if goal == "fixed":  # the paper's goal: on the table, under the gripper
            assert obs["desired_goal"][2] == pytest.approx(0.42)
        steps, truncated = 0, False
        while not truncated:
            obs, reward_value, terminated, truncated, info = env.step(env.action_space.sample())
            steps += 1
            assert not terminated and np.isfinite(reward_value)
            expected = env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
            assert reward_value == pytest.approx(float(expected))
        assert steps == 50
    finally:
        env.close()


def test_max_episode_steps_overrides_the_horizon():
    env = gym.make("reachbench/FetchReachDense-v0", max_episode_steps=7)
    env.reset(seed=0)
    truncations = [env.step(env.action_space.sample())[3] for _ in range(7)]
    env.close()
    assert truncations == [False] * 6 + [True]
