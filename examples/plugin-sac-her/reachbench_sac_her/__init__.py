"""SAC with hindsight experience replay, from stable-baselines3, as a reachbench plugin.

It builds on the harness's public SB3 base class, so only what differs from TD3 is here:
the SB3 class, SAC's entropy settings, and no external action noise.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field
from stable_baselines3 import SAC

from reachbench.api import OffPolicyConfig, SB3OffPolicyAlgorithm


class SACHERConfig(OffPolicyConfig):
    her: bool = Field(default=True, description="hindsight relabelling (HerReplayBuffer)")
    ent_coef: str | float = Field(default="auto", description="entropy coefficient, or 'auto' to learn it")
    target_entropy: str | float = Field(default="auto")


class SACHER(SB3OffPolicyAlgorithm):
    """Soft Actor-Critic (Haarnoja et al., 2018) with HER by default."""

    Config = SACHERConfig
    sb3_class = SAC
    default_actor = "sac"

    def sb3_kwargs(self) -> dict[str, Any]:
        kwargs = super().sb3_kwargs()
        kwargs.pop("action_noise")  # SAC explores through its stochastic policy
        return {**kwargs, "ent_coef": self.config.ent_coef, "target_entropy": self.config.target_entropy}
