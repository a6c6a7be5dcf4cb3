import gymnasium as gym
import numpy as np
import pytest
import torch

from reachbench.components.learned_env import LearnedModelEnv
from reachbench.components.planning import RandomShooting, make_goal_cost
from reachbench.envs import ReachTask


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
    plans = [
        RandomShooting(point_mass, cost, 4, candidates=50, horizon=3, seed=7).plan(np.zeros((2, 10)), np.ones((2, 3)))
        for _ in range(2)
    ]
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
        np.testing.assert_allclose(
            -make_goal_cost(task)(achieved, goal).numpy(), task.compute_reward(achieved.numpy(), goal.numpy()), rtol=1e-6
        )


def _learned_env(horizon=5):
    spaces = gym.spaces.Dict(
        {
            "observation": gym.spaces.Box(-np.inf, np.inf, (10,)),
            "achieved_goal": gym.spaces.Box(-np.inf, np.inf, (3,)),
            "desired_goal": gym.spaces.Box(-np.inf, np.inf, (3,)),
        }
    )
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

from reachbench.components.planning.mppi import MPPI  # noqa: E402
from reachbench.components.planning.ties import lexicographic_argmin, tie_broken_weights  # noqa: E402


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
    torch.testing.assert_close(
        tie_broken_weights(distinct, torch.tensor([[0.5, 0.1, 0.0]]), temperature), torch.softmax(-distinct / temperature, dim=1)
    )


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


# Actions of the planners before the tie-break existed (commit a939474), on fixed seeds:
# three closed-loop steps of two envs on a nonlinear model. MPPI's weighted sums round
# differently on other CPUs (other SIMD kernels), so they are compared to 1e-6, not bit for bit.
BEFORE_TIE_BREAK = {
    "rs-sparse": [
        [[-0.70191658, -0.02689373, 0.97132301, -0.66319716], [-0.59285831, -0.41201115, 0.32941639, -0.78878701]],
        [[-0.59307981, 0.90193844, 0.50765395, -0.50339329], [-0.66962326, 0.61162269, -0.94160020, 0.17284858]],
        [[-0.48313379, 0.38182986, -0.03365767, -0.53103411], [0.84300160, -0.13714564, -0.23097003, 0.41044891]],
    ],
    "mppi-sparse": [
        [[-0.05673357, -0.04986983, -0.00817071, 0.04701754], [-0.06213527, -0.06350284, -0.12616795, 0.00246612]],
        [[0.06690659, -0.06666358, -0.07892251, 0.09001496], [-0.09394268, -0.03458651, 0.03386473, 0.08981096]],
        [[-0.09221724, 0.03515030, 0.15338334, -0.00422372], [-0.22553235, 0.13065770, -0.01240572, 0.05522591]],
    ],
    "mppi-prior-sparse": [
        [[0.88192666, 0.52277249, -0.94313306, -0.83822703], [-0.02081699, -0.24272519, 0.07724236, 0.09761840]],
        [[0.92086756, 0.50587320, -0.05779497, -0.52773017], [-0.46789628, -0.06161169, -0.07852983, -0.10333740]],
        [[0.76324338, 0.52321351, -0.44633362, -0.44334695], [-0.13641265, -0.03741287, -0.44814542, 0.25605527]],
    ],
    "rs-dense": [
        [[0.12534463, 0.27188885, -0.49710059, -0.31862998], [-0.75213611, -0.55220819, 0.20785451, -0.56165922]],
        [[0.37406111, 0.62463272, -0.03993809, 0.90387130], [-0.03056741, 0.33749914, -0.49529791, -0.73911595]],
        [[0.82404494, 0.75969017, -0.58398771, -0.55097783], [0.79535580, 0.16698933, -0.66278636, 0.20675766]],
    ],
    "mppi-dense": [
        [[0.13778977, 0.08097897, -0.10054675, 0.07890221], [-0.07059458, -0.07926550, -0.04076571, -0.08340570]],
        [[0.44855115, 0.02657249, -0.20217164, 0.03076079], [-0.04412663, -0.08846638, -0.01269393, 0.02607955]],
        [[0.37134618, 0.32639527, -0.04656795, 0.02812230], [-0.17809811, 0.12208901, 0.08853285, -0.01062773]],
    ],
    "mppi-prior-dense": [
        [[0.58409739, 0.35590875, -0.34522429, 0.09846811], [0.01442620, -0.20532759, -0.02851778, 0.09432998]],
        [[0.75128424, 0.38939109, -0.36951903, -0.19514424], [-0.50179660, -0.12640050, -0.09236491, -0.25368267]],
        [[0.65222317, 0.28428924, -0.31322145, -0.22233774], [-0.19071488, 0.00084032, -0.35413378, 0.16392675]],
    ],
}


def _nonlinear(obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    nxt = obs.clone()
    nxt[:, :3] = obs[:, :3] + 0.03 * torch.tanh(action[:, :3] + 0.5 * obs[:, 3:6])
    nxt[:, 3:6] = 0.9 * obs[:, 3:6] + 0.1 * action[:, :3]
    return nxt


def _toward_goal(states: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    return torch.cat([5 * (goals - states[:, :3]), torch.zeros((len(states), 1))], dim=1)


@pytest.mark.parametrize("name", sorted(BEFORE_TIE_BREAK))
def test_tie_break_none_computes_what_the_planners_did_before(name):
    kind, reward = name.rsplit("-", 1)
    cost = make_goal_cost(ReachTask(reward))
    planner = {
        "rs": lambda: RandomShooting(_nonlinear, cost, 4, candidates=64, horizon=5, seed=11, tie_break="none"),
        "mppi": lambda: MPPI(_nonlinear, cost, 4, samples=64, horizon=5, seed=11, tie_break="none"),
        "mppi-prior": lambda: MPPI(
            _nonlinear, cost, 4, samples=32, horizon=4, iterations=2, prior=_toward_goal, seed=5, tie_break="none"
        ),
    }[kind]()
    obs = np.array([[0.0] * 10, [0.02, -0.01, 0.03] + [0.0] * 7], dtype=np.float32)
    goals = np.array([[0.1, 0.05, -0.04], [0.01, -0.02, 0.02]], dtype=np.float32)
    planner.reset(2)
    actions = []
    for _ in range(3):
        actions.append(planner.plan(obs, goals))
        obs = _nonlinear(torch.as_tensor(obs), torch.as_tensor(actions[-1])).numpy()
    np.testing.assert_allclose(np.stack(actions), np.array(BEFORE_TIE_BREAK[name]), rtol=0, atol=1e-6)


def test_an_unknown_tie_break_is_refused():
    cost = make_goal_cost(ReachTask("sparse"))
    with pytest.raises(ValueError, match="tie_break must be one of none, distance"):
        RandomShooting(point_mass, cost, 4, tie_break="nearest")
    with pytest.raises(ValueError, match="tie_break must be one of none, distance"):
        MPPI(point_mass, cost, 4, tie_break="nearest")
