import numpy as np
import torch

from reachbench.components.planning import RandomShooting, make_goal_cost
from reachbench.components.planning.mppi import MPPI
from reachbench.envs import ReachTask

RESPONSE = 0.032  # FetchReach's grip moves ~3.2 cm per unit action and step


def point_mass(obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """Known linear dynamics of the grip."""
    nxt = obs.clone()
    nxt[:, :3] = obs[:, :3] + RESPONSE * action[:, :3]
    return nxt


def closed_loop_success(planner, goals: np.ndarray, steps: int = 20) -> float:
    obs = np.zeros((len(goals), 10), dtype=np.float32)
    planner.reset(len(goals))
    for _ in range(steps):
        actions = planner.plan(obs, goals)
        obs = point_mass(torch.as_tensor(obs), torch.as_tensor(actions)).numpy()
    return float(ReachTask().is_success(obs[:, :3], goals).mean())


def fewest_samples_for(make_planner, goals, budgets, target=0.95):
    for samples in budgets:
        if closed_loop_success(make_planner(samples), goals) >= target:
            return samples
    return None


def test_mppi_reaches_goals_with_fewer_samples_than_random_shooting():
    goals = np.random.default_rng(0).uniform(-0.15, 0.15, size=(50, 3)).astype(np.float32)
    cost = make_goal_cost(ReachTask("dense"))
    mppi = lambda k: MPPI(point_mass, cost, 4, samples=k, horizon=10, seed=0)  # noqa: E731
    shooting = lambda n: RandomShooting(point_mass, cost, 4, candidates=n, horizon=10, seed=0)  # noqa: E731
    fewest = fewest_samples_for(mppi, goals, [4, 8, 16, 32, 64])
    assert fewest is not None and fewest <= 16, fewest  # measured: 8 (98% of 50 goals)
    # Random shooting with 16x as many sequences is still short of that success ...
    assert closed_loop_success(shooting(16 * fewest), goals) < 0.95
    # ... and gets there only with about a thousand.
    assert closed_loop_success(shooting(1024), goals) >= 0.95


def test_a_good_prior_seeds_the_sequence_and_fills_its_last_slot():
    goals = torch.full((3, 3), 0.1)
    proportional = lambda states, g: torch.cat([10 * (g - states[:, :3]), torch.zeros((len(states), 1))], dim=1)  # noqa: E731
    cost = make_goal_cost(ReachTask("dense"))
    planner = MPPI(point_mass, cost, 4, samples=4, horizon=5, noise_std=1e-6, prior=proportional, seed=0)
    action = planner.plan(np.zeros((3, 10)), goals.numpy())
    # With (almost) no noise the plan is the prior's rollout: its first action is the prior's.
    np.testing.assert_allclose(action, proportional(torch.zeros((3, 10)), goals).clamp(-1, 1).numpy(), atol=1e-4)
    assert planner.nominal is not None and planner.nominal.shape == (3, 5, 4)
    planner.reset(3)
    assert planner.nominal is None
    zero = MPPI(point_mass, cost, 4, samples=4, horizon=5, noise_std=1e-6, seed=0)
    np.testing.assert_allclose(zero.plan(np.zeros((3, 10)), goals.numpy()), 0.0, atol=1e-4)


def test_mppi_is_deterministic_given_its_seed():
    cost = make_goal_cost(ReachTask("sparse"), 0.1)
    plans = [
        MPPI(point_mass, cost, 4, samples=32, horizon=4, seed=3).plan(np.zeros((2, 10)), np.ones((2, 3)) * 0.1) for _ in range(2)
    ]
    np.testing.assert_array_equal(*plans)


# ---- Alg. 3 ---------------------------------------------------------------------------

from reachbench.algorithms.mbmf_mppi import MBMFMPPI  # noqa: E402
from reachbench.core.config import resolve_run_config  # noqa: E402
from reachbench.execution.single_run import execute_run  # noqa: E402
from reachbench.runlog.reader import read_run  # noqa: E402

FAST_MPPI = {
    "samples": 32,
    "plan_horizon": 3,
    "model_steps": 30,
    "model_hidden": [32, 32],
    "warmup_steps": 40,
    "net_arch": [32, 32],
    "batch_size": 32,
    "learning_starts": 32,
    "updates_per_step": 1,
    "virtual_updates": 1,
}


def test_alg3_runs_mppi_episodes_with_her_and_a_td3_prior(tmp_path):
    config = resolve_run_config("mbmf-mppi", FAST_MPPI, {"horizon": 20}, 0, {"steps": 120}, {"every": 60, "episodes": 2})
    assert config.params["her"] is True and config.params["prior"] == "td3"
    log = read_run(execute_run(config, tmp_path))
    # After the random warm-up every real episode is the MPPI actor's (Alg. 3 has no TD3 episode).
    actors = log.episodes["actor"].tolist()
    assert actors[0] == "random" and set(actors[actors.index("mpc") :]) == {"mpc"}
    assert log.summary["real_steps"] == 120
    assert not log.losses.empty and {"critic_loss"} <= set(log.losses.columns)


def test_alg3_planner_uses_the_td3_actor_as_prior():
    from reachbench.core.protocol import RealStepRecorder
    from reachbench.envs import EnvSpec, make_env

    recorder = RealStepRecorder(make_env(EnvSpec(horizon=20)), 1000, lambda e: None)
    recorder.reset(seed=0)

    class Log:
        def model(self, **v): ...
        def losses(self, **v): ...

    seeded = MBMFMPPI(MBMFMPPI.Config.model_validate(FAST_MPPI), recorder, 0, Log())
    assert isinstance(seeded.planner, MPPI) and seeded.planner.samples == 32
    states, goals = torch.zeros((2, 10)), torch.ones((2, 3))
    expected = seeded.td3.act(states.numpy(), goals.numpy())
    np.testing.assert_allclose(seeded.planner.prior(states, goals).numpy(), expected)
    zero = MBMFMPPI(MBMFMPPI.Config.model_validate({**FAST_MPPI, "prior": "zero"}), recorder, 0, Log())
    np.testing.assert_array_equal(zero.planner.prior(states, goals).numpy(), 0.0)
