"""The planner benchmark (`planner-bench`): the same frozen T_phi for every planner config of
a seed, the planners on it, its validation and the harness protocol around it."""

import numpy as np
import pytest
import torch

from reachbench.algorithms.planner_bench import PlannerBench
from reachbench.components.planning import RandomShooting
from reachbench.components.planning.mppi import MPPI
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.core.protocol import RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run

TINY = {"data_steps": 100, "model_hidden": [16, 16], "model_steps": 40, "model_batch_size": 32, "plan_horizon": 3}
HORIZON = 20


class _Log:
    def __init__(self):
        self.model_records, self.loss_records = [], []

    def model(self, **values):
        self.model_records.append(values)

    def losses(self, **values):
        self.loss_records.append(values)


def _trained(seed: int = 0, **params) -> PlannerBench:
    config = PlannerBench.Config.model_validate({**TINY, **params})
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=HORIZON)), config.data_steps, lambda episode: None)
    recorder.reset(seed=seed)
    # Whatever else happened before in the process must not change the data or the fit.
    torch.manual_seed(1000 + len(str(params)))
    np.random.seed(1000 + len(str(params)))
    bench = PlannerBench(config, recorder, seed, _Log())
    bench.train(config.data_steps)
    return bench


def test_every_planner_config_of_a_seed_plans_on_the_same_model_fit_on_the_same_data():
    mppi = _trained(planner="mppi", samples=8)
    shooting = _trained(planner="random-shooting", samples=64, tie_break="none")
    assert isinstance(mppi.planner, MPPI) and mppi.planner.samples == 8
    assert isinstance(shooting.planner, RandomShooting) and shooting.planner.candidates == 64
    for split in (False, True):
        for a, b in zip(mppi.data.split(split), shooting.data.split(split)):
            np.testing.assert_array_equal(a, b)
    for name, weights in mppi.model.state_dict().items():
        torch.testing.assert_close(weights, shooting.model.state_dict()[name], rtol=0, atol=0)
    assert mppi.fit_result.val_error == shooting.fit_result.val_error
    # A different seed: other data, another fit.
    other = _trained(seed=1, planner="mppi", samples=8)
    assert not np.array_equal(other.data.split(False)[1], mppi.data.split(False)[1])
    assert other.fit_result.val_error != mppi.fit_result.val_error
    # The model is frozen after the fit.
    assert not any(p.requires_grad for p in mppi.model.parameters())


@pytest.mark.slow
def test_runs_fit_the_same_model_and_evaluate_the_planner_at_the_end(tmp_path):
    logs = {}
    for planner, samples in (("mppi", 8), ("random-shooting", 32)):
        config = resolve_run_config(
            "planner-bench",
            {**TINY, "planner": planner, "samples": samples},
            {"horizon": HORIZON},
            0,
            {"steps": TINY["data_steps"]},
            {"every": 0, "episodes": 2},
        )
        logs[planner] = read_run(execute_run(config, tmp_path))
    mppi, shooting = logs["mppi"], logs["random-shooting"]
    for log in (mppi, shooting):
        assert log.summary["real_steps"] == TINY["data_steps"]
        assert set(log.episodes["actor"]) == {"random"}
        assert log.evaluations["step"].tolist() == [0, TINY["data_steps"]]
    np.testing.assert_array_equal(mppi.model["val_error"].dropna(), shooting.model["val_error"].dropna())
    np.testing.assert_array_equal(mppi.episodes["final_distance"], shooting.episodes["final_distance"])
    # Before the fit there is no model: the start evaluation holds the arm still, alike for both.
    assert mppi.evaluations["mean_final_distance"].iloc[0] == shooting.evaluations["mean_final_distance"].iloc[0]


def test_the_td3_prior_is_the_offline_actor_trained_on_the_same_data():
    bench = _trained(planner="mppi", samples=8, prior="td3", td3_updates=20, batch_size=16, net_arch=[16, 16])
    assert bench.td3 is not None and bench.td3.updates == 20
    assert bench.log.loss_records[-1]["updates"] == 20.0 and "critic_loss" in bench.log.loss_records[-1]
    states = torch.as_tensor(bench.data.split(False)[0][:3])
    goals = torch.full((3, 3), 0.1)
    np.testing.assert_allclose(bench.planner.prior(states, goals).numpy(), bench.td3.act(states.numpy(), goals.numpy()))
    # The zero-prior run of the same seed has the same T_phi and no TD3.
    zero = _trained(planner="mppi", samples=8)
    assert zero.td3 is None
    torch.testing.assert_close(zero.model.members[0][0].weight, bench.model.members[0][0].weight, rtol=0, atol=0)


def test_predict_starts_mppi_afresh_at_each_evaluation_episode():
    bench = _trained(planner="mppi", samples=8)
    resets = []
    original = bench.planner.reset
    bench.planner.reset = lambda batch_size=1: (resets.append(batch_size), original(batch_size))
    obs = {"observation": np.zeros((2, 10), dtype=np.float32), "desired_goal": np.full((2, 3), 0.1, dtype=np.float32)}
    for _ in range(2 * HORIZON):
        assert bench.predict(obs).shape == (2, 4)
    assert resets == [2, 2]  # at call 0 and call HORIZON
    bench.predict({**obs, "desired_goal": np.zeros((2, 3), dtype=np.float32)})  # new goals: a new episode
    assert resets == [2, 2, 2]


@pytest.mark.parametrize(
    "params, message",
    [
        ({"planner": "random-shooting", "prior": "td3", "td3_updates": 10}, "random shooting has no prior"),
        ({"prior": "td3"}, "set td3_updates > 0"),
        ({"tie_break": "nearest"}, "tie_break"),
    ],
)
def test_invalid_params_are_refused_naming_the_key(params, message):
    with pytest.raises(ReachbenchError, match=message) as error:
        resolve_run_config("planner-bench", params, {}, 0, {"steps": 2000}, where="suites/x.yaml: algorithms[0]")
    assert "suites/x.yaml: algorithms[0]" in str(error.value)


def test_a_budget_below_data_steps_is_an_error():
    config = PlannerBench.Config.model_validate(TINY)
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=HORIZON)), 50, lambda episode: None)
    recorder.reset(seed=0)
    with pytest.raises(ReachbenchError, match="set budget.steps to data_steps"):
        PlannerBench(config, recorder, 0, _Log()).train(50)
