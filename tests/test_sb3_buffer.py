"""SB3's replay buffer is sized to what the run can fill, and that changes nothing it computes."""

import pytest
import torch

from reachbench.algorithms.sb3_offpolicy import TD3
from reachbench.core.protocol import RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.single_run import seed_everything


class _Log:
    def losses(self, **values):
        pass


def _trained_actor(buffer_size: int, budget: int) -> tuple[int, list[torch.Tensor]]:
    seed_everything(0)
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=25)), budget, lambda episode: None)
    recorder.reset(seed=0)
    params = {"her": True, "learning_starts": 100, "net_arch": [32, 32], "batch_size": 32, "buffer_size": buffer_size}
    algo = TD3(TD3.Config.model_validate(params), recorder, 0, _Log())
    try:
        algo.train(budget)
    except Exception as error:  # the recorder ends training at the budget
        assert type(error).__name__ == "BudgetExhausted"
    return algo.model.replay_buffer.buffer_size, [p.detach().clone() for p in algo.model.actor.parameters()]


@pytest.mark.slow
def test_a_buffer_capped_at_the_budget_learns_exactly_what_the_full_buffer_learns():
    capped_size, capped = _trained_actor(1_000_000, 300)
    assert capped_size == 301
    # The same run with a buffer ten times the budget.
    _, full = _trained_actor(3000, 300)
    assert all(torch.equal(a, b) for a, b in zip(capped, full))
    # And the cap never raises a smaller buffer_size the user chose.
    assert _trained_actor(200, 300)[0] == 200
    assert not all(torch.equal(a, b) for a, b in zip(capped, _trained_actor(200, 300)[1]))  # it wrapped: other samples
