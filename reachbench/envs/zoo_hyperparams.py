"""rl-baselines3-zoo hyperparameters for the `reachbench/` ids (`--conf-file reachbench.envs.zoo_hyperparams`).

The zoo ships settings only for its own env ids and refuses any other id without a conf
file. These are the harness's own TD3 + HER defaults (`reachbench algorithms`), with keys
that TD3, DDPG, SAC and TQC all accept; `n_timesteps` is the acceptance budget of
`suites/baselines.yaml` and `-n` overrides it.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3 import HerReplayBuffer

_OFF_POLICY_HER: dict[str, Any] = {
    "n_timesteps": 10_000,
    "policy": "MultiInputPolicy",
    "buffer_size": 1_000_000,
    "batch_size": 256,
    "gamma": 0.95,
    "learning_rate": 1e-3,
    "tau": 0.05,
    "learning_starts": 1000,
    "replay_buffer_class": HerReplayBuffer,
    "replay_buffer_kwargs": {"goal_selection_strategy": "future", "n_sampled_goal": 4},
    "policy_kwargs": {"net_arch": [256, 256, 256]},
}

# The zoo looks an env id up first and falls back to "default": every reachbench id.
hyperparams: dict[str, dict[str, Any]] = {"default": _OFF_POLICY_HER}
