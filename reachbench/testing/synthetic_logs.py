"""Synthetic run logs: a suite run's log written from given episode and evaluation values,
without training. Tests use them to check that a claim's encoding holds on data that says
what the paper says and fails on data that does not. They are MCAP files with the run
log's channels and metadata, read back by the same loader as real logs; `reachability=False`
writes them as logs from before reachability was recorded.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType, Writer

from reachbench.core.config import RunConfig
from reachbench.core.suite import Suite, SuiteRun
from reachbench.runlog.files import log_path
from reachbench.runlog.schema import EPISODE_SCHEMA, EVALUATION_SCHEMA, RUN_METADATA, SUMMARY_METADATA

# Where FetchReach's gripper starts (metres): synthetic trajectories begin here.
START_GRIP = np.array([1.342, 0.749, 0.535])


def evaluation(
    step: int, episodes: int, success: float, mean_return: float = -10.0, reached: float | None = None, goals: int = 10
) -> dict[str, Any]:
    """One evaluation over `goals` goals with the given success rate and reachability
    (by default the success: a goal held at the last step was reached)."""
    reached = success if reached is None else reached
    hits, touched = int(round(success * goals)), int(round(reached * goals))
    return {
        "step": step,
        "episodes": episodes,
        "success_rate": hits / goals,
        "mean_return": mean_return,
        "mean_final_distance": 0.05,
        "successes": [i < hits for i in range(goals)],
        "reached_rate": touched / goals,
        "reached": [i < touched for i in range(goals)],
    }


def straight_trajectory(length: int, distance: float, goal_changes: int = 0) -> tuple[list, list]:
    """(grip, goal) of `length` steps: the goal starts `distance` from the grip along x and
    moves `goal_changes` times, at equal intervals (as reach-next moves it when reached)."""
    grip = np.tile(START_GRIP, (length + 1, 1))
    goal = np.tile(START_GRIP + np.array([distance, 0.0, 0.0]), (length + 1, 1))
    for change in range(1, goal_changes + 1):
        goal[change * (length + 1) // (goal_changes + 1) :, 1] += 0.05
    return grip.round(5).tolist(), goal.round(5).tolist()


def episode(
    index: int,
    actor: str,
    ret: float,
    success: bool,
    *,
    reached: bool | None = None,
    length: int = 50,
    distance: float = 0.1,
    goal_changes: int = 0,
    points: int | None = None,
) -> dict[str, Any]:
    """One complete training episode, the run's `index`-th, of `length` real steps. Its grip
    and goal trajectories have `points` states (default length + 1, as a real log's): fewer
    keep long synthetic runs small, and the metrics read only the first state and the goal's changes."""
    grip, goal = straight_trajectory((points or length + 1) - 1, distance, goal_changes)
    return {
        "index": index,
        "actor": actor,
        "start_step": index * length,
        "end_step": (index + 1) * length,
        "length": length,
        "return": float(ret),
        "success": bool(success),
        "reached": bool(success if reached is None else reached),
        "final_distance": 0.01 if success else distance,
        "complete": True,
        "grip": grip,
        "goal": goal,
    }


def _json(payload: Any) -> bytes:
    return json.dumps(payload, separators=(",", ":")).encode()


def write_log(
    results_dir: Path,
    config: RunConfig,
    episodes: list[dict[str, Any]],
    evaluations: list[dict[str, Any]],
    reachability: bool = True,
    provenance: dict[str, Any] | None = None,
    summary: dict[str, Any] | None = None,
) -> Path:
    """Write `config`'s finished log into `results_dir` and return its path. `provenance`
    and `summary` stand in for what a real run records (git_commit, algorithm_source, ...;
    wall_seconds, ...); by default the log says only that it is synthetic."""
    if not reachability:
        episodes = [{k: v for k, v in e.items() if k != "reached"} for e in episodes]
        evaluations = [{k: v for k, v in e.items() if k not in ("reached", "reached_rate")} for e in evaluations]
    path = log_path(Path(results_dir), config.run_id)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile="reachbench", library="reachbench-synthetic")
        for time, (topic, schema, messages) in enumerate(
            (("/episodes", EPISODE_SCHEMA, episodes), ("/evaluations", EVALUATION_SCHEMA, evaluations))
        ):
            schema_id = writer.register_schema(name=schema["title"], encoding="jsonschema", data=_json(schema))
            channel = writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_id)
            for sequence, message in enumerate(messages):
                writer.add_message(channel_id=channel, log_time=time, publish_time=time, data=_json(message), sequence=sequence)
        writer.add_metadata(
            RUN_METADATA,
            {
                "run_id": config.run_id,
                "label": config.label(),
                "config": config.canonical_json(),
                "seed": str(config.seed),
                "algorithm": config.algorithm,
                "provenance": json.dumps({"synthetic": True, **(provenance or {})}),
            },
        )
        writer.add_metadata(
            SUMMARY_METADATA, {k: json.dumps(v) for k, v in {"episodes": len(episodes), **(summary or {})}.items()}
        )
        writer.finish()
    return path


RunMaker = Callable[[SuiteRun], "tuple[list[dict[str, Any]], list[dict[str, Any]]] | None"]


def write_suite_logs(suite: Suite, results_dir: Path, make: RunMaker, reachability: bool = True) -> int:
    """Write a log for every run of `suite` that `make` gives (episodes, evaluations) for;
    a run it gives None for stays missing. Returns the number written."""
    written = 0
    for run in suite.runs:
        made = make(run)
        if made is not None:
            write_log(results_dir, run.config, *made, reachability=reachability)
            written += 1
    return written
