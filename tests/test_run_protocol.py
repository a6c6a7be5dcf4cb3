import numpy as np
import pytest

from reachbench.core.algorithm import Algorithm, AlgorithmConfig
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.core.protocol import Evaluator, RealStepRecorder, evaluation_seeds
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run


def _run(results_dir, algorithm, steps, params=None, env=None, seed=0, every=100, episodes=10):
    config = resolve_run_config(
        algorithm=algorithm,
        params=params or {},
        env=env or {},
        seed=seed,
        budget={"steps": steps},
        evaluation={"every": every, "episodes": episodes},
    )
    return config, read_run(execute_run(config, results_dir))


@pytest.mark.slow
def test_oracle_succeeds_and_every_episode_is_recorded(results_dir):
    config, log = _run(results_dir, "oracle", steps=300, episodes=20)
    assert log.evaluations.step.tolist() == [0, 100, 200, 300]
    assert (log.evaluations.success_rate >= 0.95).all()
    assert log.episodes.length.tolist() == [50] * 6
    assert set(log.episodes.actor) == {"oracle"}
    assert log.episodes.end_step.tolist() == [50, 100, 150, 200, 250, 300]
    assert log.episodes.success.all()
    assert log.summary["real_steps"] == 300
    assert np.asarray(log.episodes.grip[0]).shape == (51, 3)
    assert log.path.name == f"{config.run_id}.mcap"


@pytest.mark.slow
def test_random_stays_at_the_floor(results_dir):
    _, log = _run(results_dir, "random", steps=200, every=0, episodes=20)
    assert log.evaluations.step.tolist() == [0, 200]
    assert (log.evaluations.success_rate < 0.10).all()


@pytest.mark.slow
def test_fixed_goal_dense_oracle(results_dir):
    _, log = _run(results_dir, "oracle", steps=100, env={"goal": "fixed", "reward": "dense"}, every=0)
    assert log.evaluations.success_rate.iloc[-1] == 1.0
    assert (log.episodes["return"] < 0).all()


@pytest.mark.slow
def test_same_config_and_seed_give_identical_metrics(results_dir, tmp_path):
    params = {"her": True, "learning_starts": 100, "net_arch": [32, 32], "batch_size": 64}
    metrics = []
    for attempt in range(2):
        _, log = _run(tmp_path / f"r{attempt}", "td3", steps=300, params=params, every=150, episodes=5)
        metrics.append(
            (
                log.episodes[["return", "success", "final_distance", "length"]],
                log.evaluations[["step", "success_rate", "mean_return", "mean_final_distance"]],
                log.losses,
            )
        )
    for a, b in zip(*metrics):
        assert not a.empty
        assert a.equals(b)


def test_evaluation_goals_depend_only_on_the_seed():
    assert evaluation_seeds(3, 5) == evaluation_seeds(3, 5)
    assert evaluation_seeds(3, 5) != evaluation_seeds(4, 5)
    goals = []
    for _ in range(2):
        evaluator = Evaluator(EnvSpec(), episodes=4, seed=3)
        seen = []
        evaluator.evaluate(lambda obs: seen.append(obs["desired_goal"].copy()) or np.zeros((4, 4)), 0, 0)  # noqa: B023
        goals.append(seen[0])
    np.testing.assert_array_equal(goals[0], goals[1])
    assert len({tuple(g) for g in goals[0]}) == 4


def test_recorder_enforces_the_budget_and_action_shape():
    records = []
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=5)), budget_steps=7, on_episode=records.append)
    recorder.reset(seed=0)
    with pytest.raises(ReachbenchError, match="shape"):
        recorder.step(np.zeros(3))
    from reachbench.core.errors import BudgetExhausted

    with pytest.raises(BudgetExhausted):
        for _ in range(8):
            _, _, _, truncated, _ = recorder.step(np.zeros(4))
            if truncated:
                recorder.reset()
    assert recorder.real_steps == 7
    recorder.finish_episode(complete=False)
    assert [(r.length, r.complete) for r in records] == [(5, True), (2, False)]


class _WrongShape(Algorithm):
    Config = type("WrongShapeConfig", (AlgorithmConfig,), {})

    def train(self, total_steps):
        pass

    def predict(self, observation):
        return np.zeros((1, 2))


def test_wrong_action_shape_from_predict_is_reported(monkeypatch, results_dir):
    import reachbench.core.config as config_module
    import reachbench.execution.single_run as run_module

    monkeypatch.setattr(run_module, "load_algorithm", lambda name: _WrongShape)
    monkeypatch.setattr(config_module, "load_algorithm", lambda name: _WrongShape)
    config = resolve_run_config("wrong", {}, {}, 0, {"steps": 10})
    with pytest.raises(ReachbenchError, match=r"predict returned actions of shape \(1, 2\)"):
        execute_run(config, results_dir)
    assert list(results_dir.iterdir()) == []  # no partial or finished log left behind


def test_reached_counts_a_goal_touched_at_any_step_while_success_is_the_last_steps():
    """Section 4.3.4's sparse criterion (return > -T) against success at the final step."""
    evaluator = Evaluator(EnvSpec(horizon=40), episodes=6, seed=0)
    steps = {"t": 0}

    def reach_then_leave(obs):
        steps["t"] += 1
        toward = np.clip(10.0 * (obs["desired_goal"] - obs["achieved_goal"]), -1, 1)
        away = np.tile([0.0, 0.0, 1.0], (len(toward), 1))  # straight up, off the goal
        actions = np.zeros((len(toward), 4), dtype=np.float32)
        actions[:, :3] = toward if steps["t"] <= 25 else away
        return actions

    result = evaluator.evaluate(reach_then_leave, step=0, train_episodes=0)
    assert result.reached_rate == 1.0 and all(result.reached)
    assert result.success_rate == 0.0 and not any(result.successes)
    stay = evaluator.evaluate(lambda obs: np.zeros((len(obs["observation"]), 4), dtype=np.float32), step=0, train_episodes=0)
    assert stay.reached == stay.successes  # a policy that never moves reaches only what it started at
    evaluator.close()


def test_logged_episodes_and_evaluations_carry_reached(results_dir):
    _, log = _run(results_dir, "oracle", steps=100, every=0, episodes=5)
    assert log.episodes.reached.all() and (log.evaluations.reached_rate == 1.0).all()
    assert all(len(r) == 5 for r in log.evaluations.reached)
