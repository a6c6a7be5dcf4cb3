"""Snapshots and resuming: a run interrupted twice and resumed each time from its last
snapshot ends with the log of a run never interrupted (wall times aside)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from harness.config import resolve_run_config
from harness.run import execute_run
from harness.runlog.reader import read_run
from harness.snapshot import MAGIC, read_header, snapshot_path

# Every evaluation mark is followed by a snapshot at the next episode start.
EVERY_MARK = 1e-9
WALL_KEYS = {"wall_seconds", "real_steps_per_second", "peak_rss_mb", "second_half_seconds"}

FAST_MODEL = {"candidates": 32, "plan_horizon": 3, "model_steps": 30, "model_hidden": [16, 16], "warmup_steps": 40}
FAST_TD3 = {"net_arch": [16, 16], "batch_size": 16, "learning_starts": 16, "updates_per_step": 1}


class Killed(Exception):
    """Stands in for a SIGKILL: the attempt stops where it is, its snapshot stays."""


def _kill_at(step: int):
    def hook(real_steps: int) -> None:
        if real_steps >= step:
            raise Killed(f"killed at real step {real_steps}")
    return hook


def run_with_interruptions(config, results: Path, kills: tuple[int, ...]) -> tuple[Path, list[int]]:
    """Kill the run at each of the real steps `kills` (each attempt resuming from the last
    snapshot of the one before), then let it finish; returns its log and the steps resumed from."""
    resumed_from = []
    for step in kills:
        path = snapshot_path(results, config.run_id)
        if path.exists():
            resumed_from.append(read_header(path)["real_steps"])
        with pytest.raises(Killed):
            execute_run(config, results, on_steps=_kill_at(step), checkpoint_every=EVERY_MARK)
        assert snapshot_path(results, config.run_id).exists(), f"no snapshot before the kill at step {step}"
    resumed_from.append(read_header(snapshot_path(results, config.run_id))["real_steps"])
    log = execute_run(config, results, checkpoint_every=EVERY_MARK)
    assert not snapshot_path(results, config.run_id).exists(), "a finished run's snapshot is removed"
    return log, resumed_from


def assert_same_log(resumed: Path, uninterrupted: Path) -> None:
    a, b = read_run(resumed), read_run(uninterrupted)
    pd.testing.assert_frame_equal(a.episodes, b.episodes)
    pd.testing.assert_frame_equal(a.evaluations, b.evaluations)
    pd.testing.assert_frame_equal(a.losses, b.losses)
    pd.testing.assert_frame_equal(a.model, b.model)
    assert {k: v for k, v in a.summary.items() if k not in WALL_KEYS} == {k: v for k, v in b.summary.items() if k not in WALL_KEYS}
    assert a.config == b.config and a.meta["run_id"] == b.meta["run_id"]


CASES = {
    "mf-td3": ("mf-td3", {**FAST_TD3, "her": True}, {"horizon": 20}, 200, 40, (70, 150)),
    "mbmf-mpc": ("mbmf-mpc", {**FAST_MODEL, **FAST_TD3, "virtual_updates": 1, "gate_threshold": 10.0, "her": True},
                 {"horizon": 20, "reward": "dense"}, 200, 40, (90, 150)),
    "virtual": ("virtual", {**FAST_MODEL, **FAST_TD3, "virtual_episodes": 1, "gate_threshold": 10.0},
                {"horizon": 20}, 200, 40, (90, 150)),
    "mbmf-mppi": ("mbmf-mppi", {**FAST_MODEL, **FAST_TD3, "samples": 16, "virtual_updates": 1, "gate_threshold": 10.0},
                  {"horizon": 20, "reward": "dense"}, 160, 40, (70, 130)),
    "mpc": ("mpc", {**FAST_MODEL, "task": "reach-break"}, {"horizon": 20, "reward": "dense"}, 200, 40, (90, 150)),
    "planner-bench": ("planner-bench", {"data_steps": 200, "model_hidden": [16, 16], "model_steps": 40, "model_batch_size": 32,
                                        "plan_horizon": 3, "samples": 16, "prior": "td3", "td3_updates": 20, "net_arch": [16, 16],
                                        "batch_size": 16}, {"horizon": 20}, 200, 40, (70, 150)),
    # learning_starts past the first snapshot: the random actions' generator is saved too.
    "td3-her": ("td3", {"her": True, "net_arch": [16, 16], "batch_size": 16, "learning_starts": 60},
                {"horizon": 20}, 200, 40, (70, 150)),
}


def _config(name: str):
    algorithm, params, env, steps, every, _ = CASES[name]
    return resolve_run_config(algorithm, params, env, 0, {"steps": steps}, {"every": every, "episodes": 3})


@pytest.mark.parametrize("name", list(CASES))
def test_a_run_interrupted_twice_ends_with_the_uninterrupted_log(name, tmp_path):
    config = _config(name)
    reference = execute_run(config, tmp_path / "once", checkpoint_every=None)
    log, resumed_from = run_with_interruptions(config, tmp_path / "twice", CASES[name][-1])
    assert len(resumed_from) == 2 and 0 < resumed_from[0] < resumed_from[1] < config.budget.steps
    assert_same_log(log, reference)
