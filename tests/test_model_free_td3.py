import numpy as np
import pytest
import torch

from reachbench.algorithms.mbmf import MBMFMPC, MBMFConfig
from reachbench.algorithms.model_free_td3 import ModelFreeTD3, ModelFreeTD3Config
from reachbench.components.td3_agent import TD3AgentConfig
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import BudgetExhausted
from reachbench.core.protocol import RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run


def test_the_model_free_row_has_the_td3_defaults_of_alg2():
    """One TD3 on both sides of a model-based vs model-free comparison."""
    fields = set(TD3AgentConfig.model_fields)
    # Plus `device` (reachbench.core.devices.DeviceConfig), where the networks run, which every
    # algorithm config with a network has.
    assert fields | {"device"} == set(ModelFreeTD3Config.model_fields)
    assert fields < set(MBMFConfig.flat_fields()) and MBMFConfig.parts()["td3"] is TD3AgentConfig
    model_free, model_based = ModelFreeTD3Config(), MBMFConfig()
    for name in fields:
        assert getattr(model_free, name) == getattr(model_based.td3, name), name
    assert model_free.net_arch == [256, 256] and model_free.action_noise == 0.2 and model_free.updates_per_step == 2


def test_model_free_td3_learns_only_from_its_own_real_transitions():
    torch.manual_seed(0)
    episodes = []
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=20)), 100, episodes.append, actor="td3")
    recorder.reset(seed=0)
    params = {"net_arch": [32, 32], "batch_size": 16, "learning_starts": 32, "updates_per_step": 3, "her": True}
    algo = ModelFreeTD3(ModelFreeTD3Config.model_validate(params), recorder, 0, _NoLog())
    with pytest.raises(BudgetExhausted):
        algo.train(100)
    assert [e.actor for e in episodes] == ["td3"] * 5 and recorder.virtual_steps == 0
    assert len(algo.agent.replay) == 100 and algo.agent.replay.episodes == 5
    # Updates start once the replay holds `learning_starts` transitions: steps 32..100.
    assert algo.agent.td3.updates == 3 * (100 - 32 + 1)
    stored = algo.agent.replay.gather(np.arange(100))
    grips = np.concatenate([e.grip[:-1] for e in episodes])
    np.testing.assert_allclose(stored["achieved"], grips, atol=1e-5)


def test_model_free_td3_and_alg2_share_the_agent_class():
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=20)), 100, lambda e: None)
    recorder.reset(seed=0)
    small = {"net_arch": [32, 32], "model_hidden": [16]}
    alg2 = MBMFMPC(MBMFConfig.model_validate(small), recorder, 0, _NoLog())
    model_free = ModelFreeTD3(ModelFreeTD3Config.model_validate({"net_arch": [32, 32]}), recorder, 0, _NoLog())
    assert type(alg2.agent) is type(model_free.agent)
    assert alg2.agent.td3.config == model_free.agent.td3.config


@pytest.mark.slow
def test_mf_td3_runs_under_the_harness(results_dir):
    config = resolve_run_config(
        "mf-td3",
        {"her": True, "net_arch": [32, 32], "batch_size": 32, "learning_starts": 50},
        {"horizon": 25},
        0,
        {"steps": 150},
        {"every": 75, "episodes": 3},
    )
    log = read_run(execute_run(config, results_dir))
    assert log.summary["real_steps"] == 150 and set(log.episodes.actor) == {"td3"}
    assert log.evaluations.step.tolist() == [0, 75, 150] and not log.losses.empty


class _NoLog:
    def losses(self, **values):
        pass

    def model(self, **values):
        pass
