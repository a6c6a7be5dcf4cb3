"""The config parts of the planners: the horizon and cost every planner uses, random
shooting's candidates and tie break, and MPPI's own settings."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from reachbench.components.planning.ties import TieBreak
from reachbench.core.algorithm import ConfigPart


class PlanningConfig(ConfigPart):
    """The planning horizon and cost, and random shooting's candidates and tie break."""

    candidates: int = Field(default=1000, gt=0, description="random shooting: N action sequences")
    horizon: int = Field(default=10, gt=0, alias="plan_horizon", description="random shooting: H steps")
    tie_break: TieBreak = Field(
        default="none",
        description="random shooting: among the sequences tied at the lowest cost (sparse reward), none takes the first; distance the one of least summed predicted distance to the goal (beyond the paper)",
    )
    cost_shaping: float = Field(default=0.0, ge=0, description="sparse reward: weight of the distance added to the planning cost")


class MPPIConfig(ConfigPart):
    """MPPI's samples, temperature, perturbations and prior (its horizon and cost are `planning`'s)."""

    samples: int = Field(default=512, gt=0, description="MPPI: K perturbed sequences per step")
    temperature: float = Field(default=0.1, gt=0, description="MPPI: lambda of exp(-(S - min S) / lambda)")
    noise_std: float = Field(default=0.5, gt=0, description="MPPI: sigma of the perturbations")
    iterations: int = Field(default=1, gt=0, description="MPPI: weighted updates per real step")
    prior: Literal["td3", "zero"] = Field(default="td3", description="what seeds and extends the nominal sequence")
