"""Random shooting: N uniform action sequences of length H, all rolled out in one batch."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from reachbench.components.planning.base import Dynamics, Planner, rollout_costs, rollout_costs_and_distances
from reachbench.components.planning.costs import GoalCost
from reachbench.components.planning.ties import TieBreak, check_tie_break, lexicographic_argmin


class RandomShooting(Planner):
    """Samples `candidates` action sequences uniformly in [low, high]^(H x A), rolls all of
    them (for every env of the batch at once) through `dynamics` with one forward pass per
    horizon step, sums `cost` over the predicted achieved goals and returns each env's
    best sequence's first action. With `tie_break="distance"` the summed predicted
    distance to the goal picks among the sequences tied at the lowest cost
    (`reachbench.components.planning.ties`).

    :param dynamics: batched one-step model (torch)
    :param cost: per-step goal cost
    :param action_dim: action size
    :param candidates: N, sequences per env and step
    :param horizon: H, planning horizon
    :param goal_slice: where the achieved goal sits in the observation
    :param low: lower action bound
    :param high: upper action bound
    :param seed: seeds the candidate sampling
    :param max_rows: rows per forward pass; a large batch of envs is planned in chunks of
        whole envs so that memory stays bounded (results do not depend on it)
    :param tie_break: "none" (the first of the tied sequences) or "distance"
    :param device: where the candidates are drawn and rolled out (that of `dynamics`);
        its generator lives there, so a cuda planner draws other candidates than a cpu one
    """

    def __init__(
        self,
        dynamics: Dynamics,
        cost: GoalCost,
        action_dim: int,
        candidates: int = 1000,
        horizon: int = 10,
        goal_slice: slice = slice(0, 3),
        low: float = -1.0,
        high: float = 1.0,
        seed: int = 0,
        max_rows: int = 16_384,
        tie_break: TieBreak = "none",
        device: torch.device | str = "cpu",
    ) -> None:
        check_tie_break(tie_break)
        self.dynamics = dynamics
        self.cost = cost
        self.action_dim = action_dim
        self.candidates = candidates
        self.horizon = horizon
        self.goal_slice = goal_slice
        self.low, self.high = low, high
        self.device = torch.device(device)
        self.generator = torch.Generator(device=self.device).manual_seed(seed)
        self.max_rows = max_rows
        self.tie_break = tie_break

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])

    @torch.inference_mode()
    def plan(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        obs_t = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)
        goal_t = torch.as_tensor(np.asarray(goal, dtype=np.float32), device=self.device)
        batch, n = obs_t.shape[0], self.candidates
        sequences = torch.rand((batch, n, self.horizon, self.action_dim), generator=self.generator, device=self.device)
        sequences = self.low + (self.high - self.low) * sequences
        chunk = max(1, self.max_rows // n)
        return np.concatenate(
            [
                self._best_first_actions(obs_t[i : i + chunk], goal_t[i : i + chunk], sequences[i : i + chunk])
                for i in range(0, batch, chunk)
            ]
        )

    def _best_first_actions(self, obs_t: torch.Tensor, goal_t: torch.Tensor, sequences: torch.Tensor) -> np.ndarray:
        if self.tie_break == "distance":
            total, distance = rollout_costs_and_distances(self.dynamics, self.cost, self.goal_slice, obs_t, goal_t, sequences)
            best = lexicographic_argmin(total, distance)
        else:
            total = rollout_costs(self.dynamics, self.cost, self.goal_slice, obs_t, goal_t, sequences)
            best = total.argmin(dim=1)
        # `.cpu()` returns the tensor itself on the CPU: no copy there.
        return sequences[torch.arange(obs_t.shape[0], device=self.device), best, 0].cpu().numpy()
