"""T_phi: an MLP (or an ensemble of them) predicting the normalized change of the observation."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from reachbench.components.models.normalizer import Normalizer


def mlp(inputs: int, outputs: int, hidden: tuple[int, ...] | list[int], activation: type[nn.Module] = nn.ReLU) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(inputs, width), activation()]
        inputs = width
    layers.append(nn.Linear(inputs, outputs))
    return nn.Sequential(*layers)


class DynamicsModel(nn.Module):
    """s_{t+1} = s_t + denorm(f_phi(norm(s_t, a_t))): the network sees normalized
    (observation, action) and predicts the normalized change of the observation.

    :param obs_dim: observation size
    :param act_dim: action size
    :param hidden: hidden layer widths
    :param ensemble: members; predictions are their mean (1: a single MLP)
    :param device: where the members and normalizers live; the members are drawn on the
        CPU and then moved, so a seed draws the same initial weights on every device
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden: tuple[int, ...] | list[int] = (200, 200),
        ensemble: int = 1,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.device = torch.device(device)
        # `.to` is a no-op on the CPU.
        self.members = nn.ModuleList(mlp(obs_dim + act_dim, obs_dim, hidden) for _ in range(ensemble)).to(self.device)
        self.input_norm = Normalizer(obs_dim + act_dim, device=self.device)
        self.target_norm = Normalizer(obs_dim, device=self.device)

    def full_state_dict(self) -> dict[str, Any]:
        """The members' weights and both normalizers (which `state_dict` leaves out)."""
        return {
            "members": self.state_dict(),
            "input_norm": self.input_norm.state_dict(),
            "target_norm": self.target_norm.state_dict(),
            "training": self.training,
        }

    def load_full_state_dict(self, state: dict[str, Any]) -> None:
        self.load_state_dict(state["members"])
        self.input_norm.load_state_dict(state["input_norm"])
        self.target_norm.load_state_dict(state["target_norm"])
        self.train(state["training"])

    def fit_normalizers(self, obs: np.ndarray, action: np.ndarray, next_obs: np.ndarray) -> None:
        self.input_norm.fit(np.concatenate([obs, action], axis=-1))
        self.target_norm.fit(next_obs - obs)

    def normalized_inputs(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.input_norm.normalize(torch.cat([obs, action], dim=-1))

    def member_outputs(self, inputs: torch.Tensor) -> torch.Tensor:
        """Normalized change predicted by every member: (ensemble, batch, obs_dim)."""
        return torch.stack([member(inputs) for member in self.members])

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Predicted next observation (batched, torch)."""
        inputs = self.normalized_inputs(obs, action)
        if len(self.members) == 1:
            change = self.members[0](inputs)
        else:
            change = self.member_outputs(inputs).mean(dim=0)
        return obs + self.target_norm.denormalize(change)

    @torch.no_grad()
    def predict(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Predicted next observation (numpy, any leading batch shape)."""
        obs_t = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)
        act_t = torch.as_tensor(np.asarray(action, dtype=np.float32), device=self.device)
        # `.cpu()` returns the tensor itself on the CPU: no copy there.
        return self(obs_t, act_t).cpu().numpy()
