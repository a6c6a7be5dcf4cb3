"""Goal-conditioned replay of whole episodes, and hindsight relabelling as a separate piece.

Rewards are not stored: they are recomputed from (next achieved goal, goal) with the
task's vectorised `compute_reward` at sampling time, so relabelled goals and stored goals
are treated alike.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Batch = dict[str, np.ndarray]
ComputeReward = Callable[[np.ndarray, np.ndarray], np.ndarray]

_FIELDS = ("obs", "action", "next_obs", "goal", "achieved", "next_achieved")


class ReplayBuffer:
    """A FIFO ring of transitions (s, a, s', g, ag, ag') that remembers each transition's
    episode and its position in it (what hindsight relabelling needs).

    :param obs_dim: observation size
    :param act_dim: action size
    :param goal_dim: goal size
    :param capacity: transitions kept; the oldest are overwritten
    """

    def __init__(self, obs_dim: int, act_dim: int, goal_dim: int, capacity: int = 1_000_000) -> None:
        self.capacity = capacity
        dims = {
            "obs": obs_dim,
            "action": act_dim,
            "next_obs": obs_dim,
            "goal": goal_dim,
            "achieved": goal_dim,
            "next_achieved": goal_dim,
        }
        self._data = {name: np.zeros((capacity, dim), dtype=np.float32) for name, dim in dims.items()}
        self._episode = np.full(capacity, -1, dtype=np.int64)
        self._t = np.zeros(capacity, dtype=np.int64)
        self._lengths: list[int] = []
        self._next = 0
        self.size = 0
        self._open = False

    def __len__(self) -> int:
        return self.size

    @property
    def episodes(self) -> int:
        return len(self._lengths)

    def start_episode(self) -> None:
        """Transitions added from now on belong to a new episode."""
        self._open = False

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        next_obs: np.ndarray,
        goal: np.ndarray,
        achieved: np.ndarray,
        next_achieved: np.ndarray,
    ) -> None:
        if not self._open:
            self._lengths.append(0)
            self._open = True
        i = self._next
        for name, value in zip(_FIELDS, (obs, action, next_obs, goal, achieved, next_achieved)):
            self._data[name][i] = value
        self._episode[i] = len(self._lengths) - 1
        self._t[i] = self._lengths[-1]
        self._lengths[-1] += 1
        self._next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def state_dict(self) -> dict[str, Any]:
        """The filled rows (all of them once the ring has wrapped) and where the next goes."""
        n = self.size
        return {
            "data": {name: values[:n] for name, values in self._data.items()},
            "episode": self._episode[:n],
            "t": self._t[:n],
            "lengths": np.asarray(self._lengths, dtype=np.int64),
            "next": self._next,
            "size": n,
            "open": self._open,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n = state["size"]
        for name, values in state["data"].items():
            self._data[name][:n] = values
        self._episode[:n], self._t[:n] = state["episode"], state["t"]
        self._lengths = [int(length) for length in state["lengths"]]
        self._next, self.size, self._open = state["next"], n, state["open"]

    def indices(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.integers(0, self.size, size=n)

    def gather(self, index: np.ndarray) -> Batch:
        # Fancy indexing already copies: the batch owns its arrays.
        return {name: values[index] for name, values in self._data.items()}

    def future_indices(self, index: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """For each transition, a uniformly drawn transition of the same episode at or
        after it (the 'future' strategy); a transition whose future was overwritten keeps itself."""
        lengths = np.asarray(self._lengths)[self._episode[index]]
        left = lengths - self._t[index]
        future = (index + (rng.random(len(index)) * left).astype(np.int64)) % self.capacity
        same = self._episode[future] == self._episode[index]
        return np.where(same, future, index)

    def sample(
        self, n: int, rng: np.random.Generator, compute_reward: ComputeReward, relabel: HindsightRelabeler | None = None
    ) -> Batch:
        """A batch of `n` transitions with rewards; relabelled first if `relabel` is given."""
        index = self.indices(n, rng)
        batch = self.gather(index)
        if relabel is not None:
            relabel.apply(self, index, batch, rng)
        batch["reward"] = np.asarray(compute_reward(batch["next_achieved"], batch["goal"]), dtype=np.float32)
        return batch


@dataclass(frozen=True)
class HindsightRelabeler:
    """HER's future strategy: each sampled transition's goal is replaced, with probability
    `1 - 1 / (1 + n_sampled_goal)`, by an achieved goal of the same episode at or after it.

    :param n_sampled_goal: k of the HER paper (relabelled goals per real one)
    """

    n_sampled_goal: int = 4

    @property
    def probability(self) -> float:
        return 1.0 - 1.0 / (1.0 + self.n_sampled_goal)

    def apply(self, buffer: ReplayBuffer, index: np.ndarray, batch: Batch, rng: np.random.Generator) -> None:
        chosen = rng.random(len(index)) < self.probability
        if not chosen.any():
            return
        future = buffer.future_indices(index[chosen], rng)
        batch["goal"][chosen] = buffer.gather(future)["next_achieved"]
