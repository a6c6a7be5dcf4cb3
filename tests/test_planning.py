import gymnasium as gym
import numpy as np
import pytest
import torch

from harness.envs import ReachTask
from harness.envs.learned import LearnedModelEnv
from harness.planning import RandomShooting, make_goal_cost


def point_mass(obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """Known dynamics: the grip moves 3 cm per unit action, like FetchReach's."""
    nxt = obs.clone()
    nxt[:, :3] = obs[:, :3] + 0.03 * action[:, :3]
    return nxt


# Pure sparse cost is flat until some candidate hits the goal ball within H steps, so it
# only plans toward goals that random sequences can hit; distance shaping covers the rest.
@pytest.mark.parametrize("reward, shaping, spread", [("dense", 0.0, 0.15), ("sparse", 0.0, 0.06), ("sparse", 0.1, 0.15)])
def test_random_shooting_reaches_goals_on_known_dynamics(reward, shaping, spread):
    task = ReachTask(reward=reward)
    planner = RandomShooting(point_mass, make_goal_cost(task, shaping), action_dim=4, candidates=300, horizon=8, seed=0)
    rng = np.random.default_rng(0)
    batch = 16
    obs = np.zeros((batch, 10), dtype=np.float32)
    goals = rng.uniform(-spread, spread, size=(batch, 3)).astype(np.float32)
    planner.reset(batch)
    for _ in range(25):
        actions = planner.plan(obs, goals)
        assert actions.shape == (batch, 4) and np.all(np.abs(actions) <= 1)
        obs = point_mass(torch.as_tensor(obs), torch.as_tensor(actions)).numpy()
    assert task.is_success(obs[:, :3], goals).mean() >= 0.9


def test_planner_is_deterministic_given_its_seed():
    cost = make_goal_cost(ReachTask("dense"))
    plans = [RandomShooting(point_mass, cost, 4, candidates=50, horizon=3, seed=7).plan(np.zeros((2, 10)), np.ones((2, 3))) for _ in range(2)]
    np.testing.assert_array_equal(*plans)


def test_goal_costs_follow_the_task_reward():
    achieved = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    goal = torch.tensor([[0.03, 0.0, 0.0], [0.3, 0.0, 0.0]])
    torch.testing.assert_close(make_goal_cost(ReachTask("dense"))(achieved, goal), torch.tensor([0.03, 0.3]))
    torch.testing.assert_close(make_goal_cost(ReachTask("sparse"))(achieved, goal), torch.tensor([0.0, 1.0]))
    torch.testing.assert_close(make_goal_cost(ReachTask("sparse"), 1.0)(achieved, goal), torch.tensor([0.03, 1.3]))
    # The cost is the negative reward the env would give.
    for reward in ("dense", "sparse"):
        task = ReachTask(reward)
        np.testing.assert_allclose(-make_goal_cost(task)(achieved, goal).numpy(), task.compute_reward(achieved.numpy(), goal.numpy()), rtol=1e-6)


def _learned_env(horizon=5):
    spaces = gym.spaces.Dict({
        "observation": gym.spaces.Box(-np.inf, np.inf, (10,)),
        "achieved_goal": gym.spaces.Box(-np.inf, np.inf, (3,)),
        "desired_goal": gym.spaces.Box(-np.inf, np.inf, (3,)),
    })
    starts = np.array([np.r_[1.0, 1.0, 1.0, np.zeros(7)], np.r_[2.0, 2.0, 2.0, np.zeros(7)]])

    def predict(obs, action):
        return point_mass(torch.as_tensor(obs), torch.as_tensor(action, dtype=torch.float64)).numpy()

    env = LearnedModelEnv(predict, ReachTask("sparse"), spaces, gym.spaces.Box(-1.0, 1.0, (4,)), starts, np.ones(3), horizon)
    return env, starts


def test_learned_model_env_steps_with_the_model_and_keeps_the_task():
    env, starts = _learned_env()
    obs, _ = env.reset(seed=0)
    assert any(np.array_equal(obs["observation"], s) for s in starts)
    assert np.all(np.abs(obs["desired_goal"] - 1.0) <= 0.15)
    for t in range(5):
        previous = obs["observation"]
        obs, reward, terminated, truncated, info = env.step(np.array([2.0, 0.0, -1.0, 0.0]))  # clipped to [-1, 1]
        np.testing.assert_allclose(obs["observation"][:3], previous[:3] + [0.03, 0.0, -0.03])
        np.testing.assert_array_equal(obs["achieved_goal"], obs["observation"][:3])
        assert reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"])
        assert info["is_success"] == ReachTask().is_success(obs["achieved_goal"], obs["desired_goal"])
        assert not terminated and truncated == (t == 4)
