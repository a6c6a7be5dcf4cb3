"""Real steps per second of td3+HER through the harness vs a bare SB3 `learn()`.

Same config, same seed, same SB3 model, one process, one torch thread, run side by side.
The harness run evaluates only at the start and end on one goal, so the ratio measures
the recorder, the episode log and the MCAP writer rather than evaluation work.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import torch

from reachbench.algorithms.sb3_offpolicy import TD3
from reachbench.benchmarks.common import Row
from reachbench.core.config import resolve_run_config
from reachbench.envs import make_env
from reachbench.execution.single_run import execute_run, seed_everything
from reachbench.runlog.reader import read_run

STEPS = 1500
PARAMS = {"her": True, "learning_starts": 100}


def _bare_sb3_steps_per_second(config) -> float:
    seed_everything(config.seed)
    env = make_env(config.env)
    algo = TD3(TD3.Config.model_validate(config.params), env, config.seed, log=None)  # type: ignore[arg-type]
    started = time.perf_counter()
    algo.model.learn(total_timesteps=STEPS, log_interval=None)
    return STEPS / (time.perf_counter() - started)


def _harness_steps_per_second(config) -> float:
    """Timed like the bare run: from the start of training to its end (the run's
    `wall_seconds`), so building the SB3 model is outside both measurements."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = read_run(execute_run(config, Path(tmp))).summary
        return summary["real_steps"] / summary["wall_seconds"]


def run() -> list[Row]:
    torch.set_num_threads(1)
    config = resolve_run_config("td3", PARAMS, {"reward": "sparse"}, 0, {"steps": STEPS}, {"every": 0, "episodes": 1})
    bare = _bare_sb3_steps_per_second(config)
    harness = _harness_steps_per_second(config)
    return [
        Row("harness_overhead", "bare SB3 td3+HER", bare, "steps/s", f"{STEPS} steps"),
        Row("harness_overhead", "harness td3+HER", harness, "steps/s", "recorder + MCAP log"),
        Row("harness_overhead", "ratio reachbench/bare", harness / bare, "x", "target >= 0.95"),
    ]
