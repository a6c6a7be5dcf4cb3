"""Per-feature standardisation fitted from data."""

from __future__ import annotations

import numpy as np
import torch

# Features that never vary (std ~ 0) are only centred, never blown up.
_MIN_STD = 1e-6


class Normalizer:
    """`(x - mean) / std` per feature, in numpy and torch; identity until `fit` is called.

    :param dim: number of features
    :param device: where its tensors live: that of the inputs it normalizes
    """

    def __init__(self, dim: int, device: torch.device | str = "cpu") -> None:
        self.dim = dim
        self.device = torch.device(device)
        self.mean = torch.zeros(dim, device=self.device)
        self.std = torch.ones(dim, device=self.device)

    def fit(self, data: np.ndarray) -> None:
        data = np.asarray(data, dtype=np.float64).reshape(-1, self.dim)
        std = data.std(axis=0)
        # The statistics are computed in float64 numpy, then moved once.
        self.mean = torch.as_tensor(data.mean(axis=0), dtype=torch.float32, device=self.device)
        self.std = torch.as_tensor(np.where(std < _MIN_STD, 1.0, std), dtype=torch.float32, device=self.device)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.std + self.mean

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"mean": self.mean.clone(), "std": self.std.clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        # One copy either way: a clone on the same device, a move from another one.
        self.mean = state["mean"].to(self.device, copy=True)
        self.std = state["std"].to(self.device, copy=True)
