"""The paper's Algorithm 3 (proposed, never run there): MPPI seeded by the TD3 actor
collects the real experience, HER relabels it (future strategy), and TD3 learns from real
and, while T_phi passes its gate, virtual transitions exactly as in Alg. 2.

Only the actor differs from Alg. 2 (`reachbench.algorithms.mbmf.MBMFMPC`): the planner is MPPI with
the TD3 actor as its prior, and every episode is an MPPI episode (Alg. 3 has no separate
TD3 episode). Its episodes are logged with actor `mpc`, the planning actor. Each
while-iteration is one MPPI episode, so `refit: iteration` and `refit: episode` coincide.
"""

from __future__ import annotations

from typing import Any, Literal

import torch
from pydantic import Field

from reachbench.algorithms.mbmf import GOAL_SLICE, MBMFMPC, MBMFConfig
from reachbench.components.planning import make_goal_cost
from reachbench.components.planning.mppi import MPPI


class MBMFMPPIConfig(MBMFConfig):
    her: bool = Field(default=True, description="hindsight relabelling (future strategy), Alg. 3 lines 11-16")
    samples: int = Field(default=512, gt=0, description="MPPI: K perturbed sequences per step")
    temperature: float = Field(default=0.1, gt=0, description="MPPI: lambda of exp(-(S - min S) / lambda)")
    noise_std: float = Field(default=0.5, gt=0, description="MPPI: sigma of the perturbations")
    iterations: int = Field(default=1, gt=0, description="MPPI: weighted updates per real step")
    prior: Literal["td3", "zero"] = Field(default="td3", description="what seeds and extends the nominal sequence")


class MBMFMPPI(MBMFMPC):
    """Alg. 3: MPPI (prior: the TD3 actor) acts in the real env; HER; TD3 on real and virtual data."""

    Config = MBMFMPPIConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        c = self.config
        self.planner = MPPI(
            self.model,
            make_goal_cost(self.task, c.cost_shaping),
            self.act_dim,
            samples=c.samples,
            horizon=c.plan_horizon,
            temperature=c.temperature,
            noise_std=c.noise_std,
            iterations=c.iterations,
            prior=self._td3_prior if c.prior == "td3" else None,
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
