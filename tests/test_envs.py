import gymnasium as gym
import gymnasium_robotics
import numpy as np
import pytest

from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import validate
from reachbench.envs import EnvSpec, ReachTask, make_env
from reachbench.envs.task import FIXED_GOAL_HEIGHT, TABLE_TOP_Z

gym.register_envs(gymnasium_robotics)


def test_spec_defaults_and_validation():
    spec = EnvSpec()
    assert (spec.sim, spec.reward, spec.goal, spec.horizon) == ("mujoco", "sparse", "random", 50)
    with pytest.raises(ReachbenchError, match="sim.*unknown simulator 'bullet'.*allowed: mujoco, pybullet"):
        validate(EnvSpec, {"sim": "bullet"}, "env")
    with pytest.raises(ReachbenchError, match="reward"):
        validate(EnvSpec, {"reward": "shaped"}, "env")
    with pytest.raises(ReachbenchError, match="unknown key 'colour'"):
        validate(EnvSpec, {"colour": "red"}, "env")


def test_seeded_reset_is_deterministic_and_matches_upstream():
    ours_a, ours_b = make_env(EnvSpec()), make_env(EnvSpec())
    upstream = gym.make("FetchReach-v4")
    for seed in (0, 1, 7):
        a, _ = ours_a.reset(seed=seed)
        b, _ = ours_b.reset(seed=seed)
        u, _ = upstream.reset(seed=seed)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
            np.testing.assert_allclose(a[key], u[key])
    # And the same actions give the same trajectory.
    actions = np.random.default_rng(0).uniform(-1, 1, size=(10, 4))
    ours_a.reset(seed=3)
    upstream.reset(seed=3)
    for action in actions:
        a, ra, *_ = ours_a.step(action)
        u, ru, *_ = upstream.step(action)
        np.testing.assert_allclose(a["observation"], u["observation"])
        assert ra == ru


def test_fixed_goal_is_on_the_table_under_the_initial_grip():
    env = make_env(EnvSpec(goal="fixed", reward="dense"))
    goals = []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        goals.append(obs["desired_goal"])
        np.testing.assert_allclose(obs["desired_goal"][:2], obs["achieved_goal"][:2], atol=1e-3)
    np.testing.assert_array_equal(goals[0], goals[1])
    assert goals[0][2] == pytest.approx(FIXED_GOAL_HEIGHT)
    assert TABLE_TOP_Z < goals[0][2] < TABLE_TOP_Z + 0.03
    # The table really is where the constant says.
    unwrapped = env.unwrapped
    table = unwrapped._model_names.body_name2id["table0"]
    geom = int(np.flatnonzero(unwrapped.model.geom_bodyid == table)[0])
    assert unwrapped.data.geom_xpos[geom][2] + unwrapped.model.geom_size[geom][2] == pytest.approx(TABLE_TOP_Z)


def test_rewards_sparse_and_dense_are_vectorised():
    achieved = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    desired = np.array([[0.0, 0.0, 0.04], [0.0, 0.3, 0.4], [1.0, 1.0, 1.0]])
    np.testing.assert_array_equal(ReachTask("sparse").compute_reward(achieved, desired), [0.0, -1.0, 0.0])
    np.testing.assert_allclose(ReachTask("dense").compute_reward(achieved, desired), [-0.04, -0.5, 0.0], rtol=1e-6)
    env = make_env(EnvSpec(reward="dense"))
    obs, _ = env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(4))
    batch = env.unwrapped.compute_reward(np.stack([obs["achieved_goal"]] * 5), np.stack([obs["desired_goal"]] * 5), None)
    assert batch.shape == (5,)


def test_horizon_truncates_episodes():
    env = make_env(EnvSpec(horizon=7))
    env.reset(seed=0)
    flags = [env.step(np.zeros(4))[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]
