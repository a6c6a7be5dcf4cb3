"""Per-feature standardisation fitted from data."""

from __future__ import annotations

import numpy as np
import torch

# Features that never vary (std ~ 0) are only centred, never blown up.
_MIN_STD = 1e-6


class Normalizer:
    """`(x - mean) / std` per feature, in numpy and torch; identity until `fit` is called.

    :param dim: number of features
    """

    def __init__(self, dim: int) -> None:
        self.dim = dim
        self.mean = torch.zeros(dim)
        self.std = torch.ones(dim)

    def fit(self, data: np.ndarray) -> None:
        data = np.asarray(data, dtype=np.float64).reshape(-1, self.dim)
        std = data.std(axis=0)
        self.mean = torch.as_tensor(data.mean(axis=0), dtype=torch.float32)
        self.std = torch.as_tensor(np.where(std < _MIN_STD, 1.0, std), dtype=torch.float32)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.std + self.mean

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"mean": self.mean.clone(), "std": self.std.clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        self.mean, self.std = state["mean"].clone(), state["std"].clone()
