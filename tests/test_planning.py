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


# ---- the tie-break shared by random shooting and MPPI ------------------------------------

import hashlib  # noqa: E402

from harness.planning.mppi import MPPI  # noqa: E402
from harness.planning.ties import lexicographic_argmin, tie_broken_weights  # noqa: E402


def test_lexicographic_argmin_lets_distance_decide_only_among_the_lowest_costs():
    costs = torch.tensor([[2.0, 1.0, 1.0, 3.0], [0.0, 1.0, 1.0, 1.0]])
    distances = torch.tensor([[0.1, 0.5, 0.4, 0.0], [0.9, 0.1, 0.2, 0.3]])
    # Row 0: index 3 is nearest but costs most; among the cost-1 pair index 2 is nearer.
    # Row 1: index 0 alone has the lowest cost, however far it is.
    assert lexicographic_argmin(costs, distances).tolist() == [2, 0]


def test_tie_broken_weights_share_out_only_the_tied_sequences_weight():
    temperature = 0.5
    costs = torch.tensor([[1.0, 1.0, 1.0, 2.0, 3.0]])
    distances = torch.tensor([[0.3, 0.1, 0.2, 0.0, 0.05]])
    plain = torch.softmax(-(costs - costs.min()) / temperature, dim=1)
    weights = tie_broken_weights(costs, distances, temperature)
    torch.testing.assert_close(weights.sum(), torch.tensor(1.0))
    # Sequences above the minimum keep their weights; the tied ones keep their total ...
    torch.testing.assert_close(weights[0, 3:], plain[0, 3:])
    torch.testing.assert_close(weights[0, :3].sum(), plain[0, :3].sum())
    # ... shared in proportion to exp(-d / lambda), d the distance rescaled to [0, 1] over them.
    rescaled = torch.tensor([1.0, 0.0, 0.5])
    share = torch.softmax(-rescaled / temperature, dim=0)
    torch.testing.assert_close(weights[0, :3] / weights[0, :3].sum(), share)
    # Without a tie at the minimum nothing changes.
    distinct = torch.tensor([[0.0, 1.0, 2.0]])
    torch.testing.assert_close(tie_broken_weights(distinct, torch.tensor([[0.5, 0.1, 0.0]]), temperature),
                               torch.softmax(-distinct / temperature, dim=1))


FAR_GOAL = np.array([[0.25, -0.2, 0.1], [-0.3, 0.1, 0.0]], dtype=np.float32)  # no 3-step plan reaches it


def test_all_tied_random_shooting_executes_the_nearest_sequence():
    cost = make_goal_cost(ReachTask("sparse"))
    obs = np.zeros((2, 10), dtype=np.float32)
    planner = RandomShooting(point_mass, cost, 4, candidates=64, horizon=3, seed=4, tie_break="distance")
    action = planner.plan(obs, FAR_GOAL)
    # The same candidates, redrawn from the planner's seed: all miss, so only distance decides.
    sequences = -1.0 + 2.0 * torch.rand((2, 64, 3, 4), generator=torch.Generator().manual_seed(4))
    grip = 0.03 * sequences[..., :3].cumsum(dim=2)
    per_step = torch.linalg.vector_norm(grip - torch.as_tensor(FAR_GOAL)[:, None, None], dim=-1)
    assert per_step.min() > 0.05  # every step of every candidate misses: all costs are 3
    distances = per_step.sum(dim=2)
    nearest = sequences[torch.arange(2), distances.argmin(dim=1), 0]
    np.testing.assert_allclose(action, nearest.numpy(), rtol=1e-6)
    # Without the tie-break the first candidate is taken.
    plain = RandomShooting(point_mass, cost, 4, candidates=64, horizon=3, seed=4).plan(obs, FAR_GOAL)
    np.testing.assert_allclose(plain, sequences[:, 0, 0].numpy(), rtol=1e-6)


def _closed_loop_distance(planner, goals: np.ndarray, steps: int) -> np.ndarray:
    obs = np.zeros((len(goals), 10), dtype=np.float32)
    planner.reset(len(goals))
    for _ in range(steps):
        obs = point_mass(torch.as_tensor(obs), torch.as_tensor(planner.plan(obs, goals))).numpy()
    return np.linalg.norm(obs[:, :3] - goals, axis=1)


@pytest.mark.parametrize("planner", ["random-shooting", "mppi"])
def test_with_every_cost_tied_both_planners_follow_the_distance(planner):
    cost = make_goal_cost(ReachTask("sparse"))

    def make(tie_break):
        if planner == "mppi":
            return MPPI(point_mass, cost, 4, samples=64, horizon=3, seed=0, tie_break=tie_break)
        return RandomShooting(point_mass, cost, 4, candidates=64, horizon=3, seed=0, tie_break=tie_break)

    start = np.linalg.norm(FAR_GOAL, axis=1)  # 0.34 m and 0.32 m
    followed = _closed_loop_distance(make("distance"), FAR_GOAL, steps=25)
    assert (followed < 0.05).all(), followed  # reached: 25 steps of at most 5 cm per axis
    # Without it the sparse cost is flat until a sequence hits the ball: the plan goes nowhere.
    untied = _closed_loop_distance(make("none"), FAR_GOAL, steps=25)
    assert (untied > 0.5 * start).all(), untied


# Outputs of the planners before the tie-break existed (commit a939474), on fixed seeds:
# three closed-loop steps of two envs on a nonlinear model; sha256 of the float32 actions.
BEFORE_TIE_BREAK = {
    "rs-sparse": "0780c60d0a8e8eebefe1ffc162498fac", "mppi-sparse": "959184e400aebfe8f312d29694c3bd48",
    "mppi-prior-sparse": "8a48c185c8a4db274386842abd2048b2", "rs-dense": "c85f12cec52ce8427bd8e6d2bb853eb9",
    "mppi-dense": "92b5464c0509fad7633ef65fe735c110", "mppi-prior-dense": "317ccca616620afa2de1114b63671687",
}


def _nonlinear(obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    nxt = obs.clone()
    nxt[:, :3] = obs[:, :3] + 0.03 * torch.tanh(action[:, :3] + 0.5 * obs[:, 3:6])
    nxt[:, 3:6] = 0.9 * obs[:, 3:6] + 0.1 * action[:, :3]
    return nxt


def _toward_goal(states: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    return torch.cat([5 * (goals - states[:, :3]), torch.zeros((len(states), 1))], dim=1)


@pytest.mark.parametrize("name", sorted(BEFORE_TIE_BREAK))
def test_tie_break_none_computes_exactly_what_the_planners_did_before(name):
    kind, reward = name.rsplit("-", 1)
    cost = make_goal_cost(ReachTask(reward))
    planner = {
        "rs": lambda: RandomShooting(_nonlinear, cost, 4, candidates=64, horizon=5, seed=11, tie_break="none"),
        "mppi": lambda: MPPI(_nonlinear, cost, 4, samples=64, horizon=5, seed=11, tie_break="none"),
        "mppi-prior": lambda: MPPI(_nonlinear, cost, 4, samples=32, horizon=4, iterations=2, prior=_toward_goal, seed=5, tie_break="none"),
    }[kind]()
    obs = np.array([[0.0] * 10, [0.02, -0.01, 0.03] + [0.0] * 7], dtype=np.float32)
    goals = np.array([[0.1, 0.05, -0.04], [0.01, -0.02, 0.02]], dtype=np.float32)
    planner.reset(2)
    actions = []
    for _ in range(3):
        actions.append(planner.plan(obs, goals))
        obs = _nonlinear(torch.as_tensor(obs), torch.as_tensor(actions[-1])).numpy()
    digest = hashlib.sha256(np.ascontiguousarray(np.stack(actions), dtype=np.float32).tobytes()).hexdigest()[:32]
    assert digest == BEFORE_TIE_BREAK[name]


def test_an_unknown_tie_break_is_refused():
    cost = make_goal_cost(ReachTask("sparse"))
    with pytest.raises(ValueError, match="tie_break must be one of none, distance"):
        RandomShooting(point_mass, cost, 4, tie_break="nearest")
    with pytest.raises(ValueError, match="tie_break must be one of none, distance"):
        MPPI(point_mass, cost, 4, tie_break="nearest")
