"""The `device` param (cpu | cuda | auto): cpu keeps every run id and every number of
before; cuda/auto are other runs; a cuda that is not there is refused at config time."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from reachbench.algorithms.mbmf_mppi import MBMFMPPI
from reachbench.algorithms.sb3_offpolicy import TD3 as SB3TD3
from reachbench.components.models import DynamicsModel, ModelTrainer, ModelTrainingConfig, Normalizer, TransitionData
from reachbench.components.planning import RandomShooting, make_goal_cost
from reachbench.components.planning.mppi import MPPI
from reachbench.components.td3_learner import TD3Learner, TD3LearnerConfig
from reachbench.core.algorithm_registry import available_names, load_algorithm
from reachbench.core.config import resolve_run_config
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.core.errors import BudgetExhausted, ReachbenchError
from reachbench.core.protocol import RealStepRecorder
from reachbench.core.suite import load_suite
from reachbench.envs import EnvSpec, ReachTask, make_env

REPO = Path(__file__).resolve().parents[1]
#: Every built-in algorithm's default `model_dump(mode="json")`, written before `device` existed
#: (since then `tie_break` joined the model-based family's defaults, a deliberate change of
#: their run ids: a default that changes must change here too).
BEFORE = json.loads((REPO / "tests/data/default_params_before_device.json").read_text())
#: Run ids that `reachbench run suites/paper/fig8.yaml --profile paper --dry-run` prints (the
#: same with or without `device`; the model-based ones as of `tie_break`).
FIG8_IDS = {("mppi", 0): "daa854b599ffa4fd", ("mbmf-mpc", 0): "c8c186cc56afe74f", ("td3-her", 0): "ca618c2720bfe1e1"}
NO_CUDA = "'cuda' asked for but torch.cuda.is_available() is False (allowed: cpu, cuda, auto)"
WITH_DEVICE = ["ddpg", "td3", "mpc", "mbmf-mpc", "virtual", "mbmf-mppi", "mf-td3", "planner-bench"]


@pytest.fixture
def no_cuda(monkeypatch):
    """This machine as a CPU-only one, whatever it has."""
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)


# ---- run ids -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(BEFORE))
def test_default_dump_is_the_one_of_before_device(name):
    assert name in available_names()
    dump = load_algorithm(name).Config().model_dump(mode="json")
    assert "device" not in dump
    assert dump == BEFORE[name]


def test_every_algorithm_with_a_network_has_the_shared_device_field():
    for name in WITH_DEVICE:
        config_cls = load_algorithm(name).Config
        assert issubclass(config_cls, DeviceConfig), name
        assert config_cls.model_fields["device"].default == "cpu"
    for name in ("oracle", "random"):
        assert "device" not in load_algorithm(name).Config.model_fields


@pytest.mark.slow
def test_fig8_run_ids_are_unchanged():
    suite = load_suite(REPO / "suites/paper/fig8.yaml", "paper")
    ids = {(run.label, run.config.seed): run.run_id for run in suite.runs}
    assert {key: ids[key] for key in FIG8_IDS} == FIG8_IDS


@pytest.mark.parametrize("name", WITH_DEVICE)
@pytest.mark.parametrize("device", ["cpu", "cuda", "auto"])
def test_dumps_validate_back_to_the_same_config(name, device):
    config_cls = load_algorithm(name).Config
    config = config_cls(device=device)  # the field alone: availability is checked by resolve_run_config
    dump = config.model_dump(mode="json")
    assert ("device" in dump) == (device != "cpu")
    assert config_cls.model_validate(dump) == config
    assert config_cls.model_validate(json.loads(config.model_dump_json())) == config


@pytest.mark.parametrize("name", WITH_DEVICE)
def test_cpu_keeps_the_run_id_and_another_device_changes_it(name):
    def run_id(params):
        return resolve_run_config(name, params, {}, 0, {"steps": 3000}).run_id

    assert run_id({"device": "cpu"}) == run_id({})
    assert run_id({"device": "auto"}) != run_id({})
    assert resolve_run_config(name, {"device": "auto"}, {}, 0, {"steps": 3000}).params["device"] == "auto"


# ---- resolution and errors ------------------------------------------------------------------
def test_auto_resolves_to_cpu_without_cuda_and_to_cuda_with_it(no_cuda, monkeypatch):
    assert resolve("auto") == torch.device("cpu")
    assert resolve("cpu") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve("auto") == torch.device("cuda")


def test_cuda_without_cuda_is_a_clear_error(no_cuda):
    with pytest.raises(ReachbenchError) as error:
        resolve("cuda")
    assert str(error.value) == f"params.device: {NO_CUDA}"
    with pytest.raises(ReachbenchError) as error:
        resolve_run_config("td3", {"device": "cuda"}, {}, 0, {"steps": 100})
    assert str(error.value) == f"run: algorithm 'td3' params.device: {NO_CUDA}"


def test_an_unknown_device_is_refused_naming_the_key_and_the_allowed_values():
    with pytest.raises(ReachbenchError, match=r"params: key 'device': Input should be 'cpu', 'cuda' or 'auto' \(got 'tpu'\)"):
        resolve_run_config("mf-td3", {"device": "tpu"}, {}, 0, {"steps": 100})
    with pytest.raises(ReachbenchError, match=r"params.device: unknown device 'tpu' \(allowed: cpu, cuda, auto\)"):
        resolve("tpu")


# ---- cpu computes what no device argument computes --------------------------------------------
def _batch(rng: np.random.Generator, n: int = 32) -> dict[str, np.ndarray]:
    return {
        "obs": rng.standard_normal((n, 10)).astype(np.float32),
        "goal": rng.standard_normal((n, 3)).astype(np.float32),
        "action": rng.uniform(-1, 1, (n, 4)).astype(np.float32),
        "reward": -(rng.random(n) < 0.7).astype(np.float32),
        "next_obs": rng.standard_normal((n, 10)).astype(np.float32),
    }


def _td3_run(**device):
    rng = np.random.default_rng(0)
    torch.manual_seed(0)
    td3 = TD3Learner(10, 3, 4, TD3LearnerConfig(net_arch=[32, 32]), **device)
    td3.fit_normalizer(rng.standard_normal((50, 10)), rng.standard_normal((50, 3)))
    losses = [td3.update(_batch(rng)) for _ in range(6)]
    actions = td3.act(rng.standard_normal((5, 10)).astype(np.float32), rng.standard_normal((5, 3)).astype(np.float32))
    return losses, actions, [p.detach().clone() for p in [*td3.actor.parameters(), *td3.critics_target.parameters()]]


@pytest.mark.slow
def test_td3_learner_on_cpu_computes_what_it_computes_without_a_device():
    losses, actions, params = _td3_run()
    cpu_losses, cpu_actions, cpu_params = _td3_run(device="cpu")
    assert cpu_losses == losses
    np.testing.assert_array_equal(cpu_actions, actions)
    assert all(torch.equal(a, b) for a, b in zip(cpu_params, params))


def _model_run(**device):
    rng = np.random.default_rng(0)
    torch.manual_seed(1)
    data = TransitionData(10, 4, 0.2, seed=0)
    for _ in range(200):
        obs, action = rng.standard_normal(10), rng.uniform(-1, 1, 4)
        data.add(obs, action, obs + 0.1 * np.tanh(np.concatenate([action, action, action[:2]])))
    model = DynamicsModel(10, 4, [32, 32], ensemble=2, **device)
    fit = ModelTrainer(model, ModelTrainingConfig(steps=60, eval_every=20), seed=0).fit(data)
    obs, goal = rng.standard_normal((3, 10)).astype(np.float32), 0.1 * rng.standard_normal((3, 3)).astype(np.float32)
    cost = make_goal_cost(ReachTask("sparse"), 0.5)
    shooting = RandomShooting(model, cost, 4, candidates=40, horizon=4, seed=3, tie_break="distance", **device)
    mppi = MPPI(model, cost, 4, samples=40, horizon=4, seed=4, **device)
    mppi.reset(3)
    return (
        fit.record(),
        fit.curve,
        model.predict(rng.standard_normal((7, 10)), rng.uniform(-1, 1, (7, 4))),
        [shooting.plan(obs, goal) for _ in range(2)],
        [mppi.plan(obs, goal) for _ in range(2)],
    )


@pytest.mark.slow
def test_dynamics_model_trainer_and_planners_on_cpu_compute_what_they_compute_without_a_device():
    record, curve, predicted, shooting, mppi = _model_run()
    cpu_record, cpu_curve, cpu_predicted, cpu_shooting, cpu_mppi = _model_run(device="cpu")
    assert (cpu_record, cpu_curve) == (record, curve)
    np.testing.assert_array_equal(cpu_predicted, predicted)
    for a, b in zip(cpu_shooting + cpu_mppi, shooting + mppi):
        np.testing.assert_array_equal(a, b)


def test_normalizer_lives_on_its_device_and_its_state_is_copied():
    norm = Normalizer(3, device="cpu")
    assert norm.mean.device == norm.std.device == torch.device("cpu")
    norm.fit(np.array([[0.0, 1.0, 5.0], [2.0, 3.0, 5.0]]))
    state = norm.state_dict()
    other = Normalizer(3, device=torch.device("cpu"))
    other.load_state_dict(state)
    state["mean"] += 1.0
    torch.testing.assert_close(other.mean, torch.tensor([1.0, 2.0, 5.0]))
    torch.testing.assert_close(other.std, torch.tensor([1.0, 1.0, 1.0]))


# ---- the device reaches every piece -------------------------------------------------------------
def _algorithm(cls, params):
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=10)), 100, lambda episode: None)
    recorder.reset(seed=0)

    class Log:
        def model(self, **values): ...
        def losses(self, **values): ...

    return cls(cls.Config.model_validate(params), recorder, 0, Log())


def test_auto_puts_alg3s_model_planner_and_td3_on_the_resolved_device(no_cuda):
    algo = _algorithm(MBMFMPPI, {"device": "auto", "model_hidden": [8], "net_arch": [8], "samples": 8})
    cpu = torch.device("cpu")
    assert algo.device == algo.model.device == algo.planner.device == algo.agent.td3.device == cpu
    assert {p.device for p in [*algo.model.parameters(), *algo.agent.td3.actor.parameters()]} == {cpu}
    assert algo.planner.generator.device == cpu


def test_sb3_gets_the_resolved_device(no_cuda):
    algo = _algorithm(SB3TD3, {"device": "auto", "net_arch": [8], "buffer_size": 100})
    assert algo.model.device == torch.device("cpu")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a GPU")
def test_on_cuda_every_piece_runs_there():
    cuda = torch.device("cuda")
    losses, actions, params = _td3_run(device=cuda)
    assert np.isfinite([record["critic_loss"] for record in losses]).all() and actions.shape == (5, 4)
    assert {p.device.type for p in params} == {"cuda"}
    record, _, predicted, shooting, mppi = _model_run(device=cuda)
    assert np.isfinite(predicted).all() and all(a.shape == (3, 4) for a in shooting + mppi)
    algo = _algorithm(
        MBMFMPPI,
        {
            "device": "cuda",
            "model_hidden": [8],
            "net_arch": [8],
            "samples": 8,
            "warmup_steps": 20,
            "learning_starts": 8,
            "batch_size": 8,
        },
    )
    with pytest.raises(BudgetExhausted):  # the recorder ends training at its budget
        algo.train(100)
    assert algo.predict({"observation": np.zeros((2, 10)), "desired_goal": np.zeros((2, 3))}).shape == (2, 4)


def test_the_log_records_where_the_run_resolved_its_device(tmp_path, no_cuda):
    from reachbench.execution.single_run import execute_run
    from reachbench.runlog.reader import read_run

    params = {"device": "auto", "net_arch": [8], "batch_size": 8, "learning_starts": 8}
    config = resolve_run_config("mf-td3", params, {"horizon": 10}, 0, {"steps": 20}, {"every": 0, "episodes": 1})
    log = read_run(execute_run(config, tmp_path))
    assert log.config["params"]["device"] == "auto"
    assert json.loads(log.meta["provenance"])["torch_device"] == "cpu"
