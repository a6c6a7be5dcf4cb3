"""The real transitions D that train T_phi, with a fixed held-out validation split."""

from __future__ import annotations

from typing import Any

import numpy as np


class TransitionData:
    """Growing arrays of real (observation, action, next observation) triples.

    Each transition is assigned to the validation split once, when it is added, so a
    transition used for validation is never trained on, however often the model is refit.

    :param obs_dim: observation size
    :param act_dim: action size
    :param val_fraction: probability that a new transition is held out
    :param seed: seeds the split
    """

    def __init__(self, obs_dim: int, act_dim: int, val_fraction: float = 0.1, seed: int = 0) -> None:
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.val_fraction = val_fraction
        self._rng = np.random.default_rng(seed)
        self._obs = np.zeros((1024, obs_dim), dtype=np.float32)
        self._act = np.zeros((1024, act_dim), dtype=np.float32)
        self._next = np.zeros((1024, obs_dim), dtype=np.float32)
        self._val = np.zeros(1024, dtype=bool)
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs: np.ndarray, action: np.ndarray, next_obs: np.ndarray) -> None:
        if self.size == len(self._obs):
            for name in ("_obs", "_act", "_next", "_val"):
                old = getattr(self, name)
                setattr(self, name, np.concatenate([old, np.zeros_like(old)]))
        self._obs[self.size] = obs
        self._act[self.size] = action
        self._next[self.size] = next_obs
        # Never hold out the first transition, so there is always something to train on.
        self._val[self.size] = self.size > 0 and self._rng.random() < self.val_fraction
        self.size += 1

    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "obs": self._obs[:n],
            "act": self._act[:n],
            "next": self._next[:n],
            "val": self._val[:n],
            "capacity": len(self._obs),
            "rng": self._rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n, capacity = len(state["obs"]), state["capacity"]
        for name, key in (("_obs", "obs"), ("_act", "act"), ("_next", "next"), ("_val", "val")):
            array = np.zeros((capacity, *getattr(self, name).shape[1:]), dtype=getattr(self, name).dtype)
            array[:n] = state[key]
            setattr(self, name, array)
        self.size = n
        self._rng.bit_generator.state = state["rng"]

    def split(self, validation: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(obs, action, next_obs) of the training (False) or validation (True) split."""
        mask = self._val[: self.size] == validation
        return self._obs[: self.size][mask], self._act[: self.size][mask], self._next[: self.size][mask]

    def observations(self) -> np.ndarray:
        """Every observed state (both splits): where model rollouts may start."""
        return self._obs[: self.size]
