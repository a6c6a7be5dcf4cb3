"""The paper's Algorithm 3 (proposed, never run there): MPPI seeded by the TD3 actor
collects the real experience, HER relabels it (future strategy), and TD3 learns from real
and, while T_phi passes its gate, virtual transitions exactly as in Alg. 2.

Only the actor differs from Alg. 2 (`reachbench.algorithms.mbmf.MBMFMPC`): the planner is MPPI with
the TD3 actor as its prior, and every episode is an MPPI episode (Alg. 3 has no separate
TD3 episode). Its episodes are logged with actor `mpc`, the planning actor. Each
while-iteration is one MPPI episode, so `refit: iteration` and `refit: episode` coincide.
"""

from __future__ import annotations

from typing import Any

import torch

from reachbench.algorithms.mbmf import GOAL_SLICE, MBMFMPC, MBMFConfig
from reachbench.components.planning import make_goal_cost
from reachbench.components.planning.config import MPPIConfig
from reachbench.components.planning.mppi import MPPI
from reachbench.components.td3_agent import TD3AgentConfig


class MBMFMPPIConfig(MBMFConfig):
    """Alg. 2's config with HER on (Alg. 3 lines 11-16) and MPPI in place of random shooting."""

    td3: TD3AgentConfig = TD3AgentConfig(her=True)
    mppi: MPPIConfig = MPPIConfig()


class MBMFMPPI(MBMFMPC):
    """Alg. 3: MPPI (prior: the TD3 actor) acts in the real env; HER; TD3 on real and virtual data."""

    Config = MBMFMPPIConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        c = self.config
        self.planner = MPPI(
            self.model,
            make_goal_cost(self.task, c.planning.cost_shaping),
            self.act_dim,
            samples=c.mppi.samples,
            horizon=c.planning.horizon,
            temperature=c.mppi.temperature,
            noise_std=c.mppi.noise_std,
            iterations=c.mppi.iterations,
            prior=self._td3_prior if c.mppi.prior == "td3" else None,
            goal_slice=GOAL_SLICE,
            seed=self.seed,
            device=self.device,
        )

    def _td3_prior(self, states: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        # Tensor to tensor on the planner's device: no round trip through numpy.
        return self.agent.td3.act_tensor(states, goals)

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            self.safe_point()
            self.fit_model()
            self.agent.refresh_normalizer()
            self.agent.start_episode()
            try:
                self.mpc_episode()
            finally:
                self.flush_losses()
