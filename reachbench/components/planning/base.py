"""What every planner offers: `plan(obs_batch, goal_batch) -> actions`, and a reset hook."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from reachbench.components.planning.costs import GoalCost

#: Batched one-step prediction: (observations (B, D), actions (B, A)) -> next observations (B, D).
Dynamics = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def rollout_costs(
    dynamics: Dynamics, cost: GoalCost, goal_slice: slice, obs: torch.Tensor, goal: torch.Tensor, sequences: torch.Tensor
) -> torch.Tensor:
    """Summed cost of each of the sequences (B, N, H, A) from `obs` (B, D) toward `goal`
    (B, G): every sequence of every env in one model pass per horizon step. Returns (B, N)."""
    return _rollout(dynamics, cost, goal_slice, obs, goal, sequences, track_distance=False)[0]


def rollout_costs_and_distances(
    dynamics: Dynamics, cost: GoalCost, goal_slice: slice, obs: torch.Tensor, goal: torch.Tensor, sequences: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """`rollout_costs` and, from the same pass, each sequence's summed predicted distance
    to the goal (B, N): the tie-break of `reachbench.components.planning.ties`."""
    costs, distances = _rollout(dynamics, cost, goal_slice, obs, goal, sequences, track_distance=True)
    assert distances is not None
    return costs, distances


def _rollout(
    dynamics: Dynamics,
    cost: GoalCost,
    goal_slice: slice,
    obs: torch.Tensor,
    goal: torch.Tensor,
    sequences: torch.Tensor,
    track_distance: bool,
) -> tuple[torch.Tensor, torch.Tensor | None]:
    batch, n, horizon, action_dim = sequences.shape
    state = obs.repeat_interleave(n, dim=0)
    goals = goal.repeat_interleave(n, dim=0)
    # Accumulators on the inputs' device (the planner's).
    total = torch.zeros(batch * n, device=obs.device)
    distance = torch.zeros(batch * n, device=obs.device) if track_distance else None
    for h in range(horizon):
        state = dynamics(state, sequences[:, :, h].reshape(batch * n, action_dim))
        achieved = state[:, goal_slice]
        total += cost(achieved, goals)
        if distance is not None:
            distance += torch.linalg.vector_norm(achieved - goals, dim=-1)
    return total.view(batch, n), None if distance is None else distance.view(batch, n)


class Planner(ABC):
    """Chooses the first action of a planned sequence for each (observation, goal) pair.

    Model-predictive use calls `plan` once per real step and executes its result; a
    planner that keeps state between steps (MPPI's warm-started sequence) clears it in
    `reset`, called at the start of each episode.
    """

    def reset(self, batch_size: int = 1) -> None:  # noqa: B027  (optional: a stateless planner needs nothing)
        """Start of an episode for `batch_size` parallel envs."""

    def state_dict(self) -> dict[str, Any]:
        """What later plans depend on (generators, a warm-started sequence); none by default."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:  # noqa: B027  (optional, as reset)
        """Take back a `state_dict()`."""

    @abstractmethod
    def plan(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Actions (B, A) for observations (B, D) and desired goals (B, G)."""
