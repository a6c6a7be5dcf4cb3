"""Model predictive path integral control (Williams et al., 2017), seeded by a policy prior:
the planner of the paper's Algorithm 3.

Per real step: K noisy perturbations of a nominal control sequence are rolled out through
the model in one batched pass per horizon step; their costs S give weights
exp(-(S - min S) / temperature), and the nominal sequence becomes the weighted mean of the
perturbed ones (repeated `iterations` times). The first action is executed; the sequence
is shifted by one and its last slot filled by the prior's action at the sequence's
predicted final state (Alg. 3, line 10). At an episode's start the nominal sequence is the
prior rolled through the model (line 4). A zero prior gives plain MPPI. With
`tie_break="distance"` the summed predicted distance to the goal shares out the weight of
the sequences tied at the lowest cost (`reachbench.components.planning.ties`, the rule random shooting
uses too); by default ties are left to the weights.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from reachbench.components.planning.base import Dynamics, Planner, rollout_costs, rollout_costs_and_distances
from reachbench.components.planning.costs import GoalCost
from reachbench.components.planning.ties import TieBreak, check_tie_break, tie_broken_weights

#: (states (B, D), goals (B, G)) -> actions (B, A), all torch.
Prior = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def zero_prior(action_dim: int) -> Prior:
    return lambda states, goals: torch.zeros((states.shape[0], action_dim), device=states.device)


class MPPI(Planner):
    """MPPI over a batched one-step model.

    :param dynamics: batched one-step model (torch)
    :param cost: per-step goal cost
    :param action_dim: action size
    :param samples: K, perturbed sequences per env and iteration
    :param horizon: H, planning horizon
    :param temperature: lambda of the weights exp(-(S - min S) / lambda)
    :param noise_std: sigma of the Gaussian perturbations
    :param iterations: weighted updates of the nominal sequence per real step
    :param prior: the policy that seeds and extends the nominal sequence (None: zeros)
    :param goal_slice: where the achieved goal sits in the observation
    :param low: lower action bound
    :param high: upper action bound
    :param seed: seeds the perturbations
    :param tie_break: "none" (tied sequences weigh alike) or "distance"
    :param device: where the perturbations are drawn, the nominal sequence is kept and the
        rollouts run (that of `dynamics`; a prior gets and returns tensors there)
    """

    def __init__(
        self,
        dynamics: Dynamics,
        cost: GoalCost,
        action_dim: int,
        samples: int = 512,
        horizon: int = 10,
        temperature: float = 0.1,
        noise_std: float = 0.5,
        iterations: int = 1,
        prior: Prior | None = None,
        goal_slice: slice = slice(0, 3),
        low: float = -1.0,
        high: float = 1.0,
        seed: int = 0,
        tie_break: TieBreak = "none",
        device: torch.device | str = "cpu",
    ) -> None:
        check_tie_break(tie_break)
        self.dynamics = dynamics
        self.cost = cost
        self.action_dim = action_dim
        self.samples = samples
        self.horizon = horizon
        self.temperature = temperature
        self.noise_std = noise_std
        self.iterations = iterations
        self.prior = prior or zero_prior(action_dim)
        self.goal_slice = goal_slice
        self.low, self.high = low, high
        self.device = torch.device(device)
        self.generator = torch.Generator(device=self.device).manual_seed(seed)
        self.tie_break = tie_break
        self.nominal: torch.Tensor | None = None  # (B, H, A)

    def reset(self, batch_size: int = 1) -> None:
        self.nominal = None

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state(), "nominal": self.nominal}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])
        self.nominal = None if state["nominal"] is None else state["nominal"].to(self.device)

    def _roll_prior(self, obs: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        actions, state = [], obs
        for _ in range(self.horizon):
            action = self.prior(state, goal).clamp(self.low, self.high)
            actions.append(action)
            state = self.dynamics(state, action)
        return torch.stack(actions, dim=1)

    def _final_state(self, obs: torch.Tensor, sequence: torch.Tensor) -> torch.Tensor:
        state = obs
        for h in range(self.horizon):
            state = self.dynamics(state, sequence[:, h])
        return state

    def _weights(self, obs: torch.Tensor, goal: torch.Tensor, sequences: torch.Tensor) -> torch.Tensor:
        """exp(-(S - min S) / lambda), normalised per env; ties shared out by distance on request."""
        if self.tie_break == "distance":
            costs, distances = rollout_costs_and_distances(self.dynamics, self.cost, self.goal_slice, obs, goal, sequences)
            return tie_broken_weights(costs, distances, self.temperature)
        costs = rollout_costs(self.dynamics, self.cost, self.goal_slice, obs, goal, sequences)
        return torch.softmax(-(costs - costs.min(dim=1, keepdim=True).values) / self.temperature, dim=1)

    @torch.inference_mode()
    def plan(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        obs_t = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)
        goal_t = torch.as_tensor(np.asarray(goal, dtype=np.float32), device=self.device)
        if self.nominal is None or self.nominal.shape[0] != obs_t.shape[0]:
            self.nominal = self._roll_prior(obs_t, goal_t)
        nominal = self.nominal
        for _ in range(self.iterations):
            noise = torch.randn(
                (obs_t.shape[0], self.samples, self.horizon, self.action_dim), generator=self.generator, device=self.device
            )
            sequences = (nominal[:, None] + self.noise_std * noise).clamp(self.low, self.high)
            weights = self._weights(obs_t, goal_t, sequences)
            nominal = (weights[:, :, None, None] * sequences).sum(dim=1)
        action = nominal[:, 0].clone()
        last = self.prior(self._final_state(obs_t, nominal), goal_t).clamp(self.low, self.high)
        self.nominal = torch.cat([nominal[:, 1:], last[:, None]], dim=1)
        # `.cpu()` returns the tensor itself on the CPU: no copy there.
        return action.cpu().numpy()
