"""Reading run logs back into pandas DataFrames (one row per episode / evaluation)."""

from __future__ import annotations

import json
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from mcap.exceptions import McapError
from mcap.reader import make_reader
from zstandard import ZstdError

from reachbench.core.errors import ReachbenchError
from reachbench.runlog.files import FINISHED_SUFFIX
from reachbench.runlog.schema import EVALUATION_EPISODES, RUN_METADATA, SUMMARY_METADATA


@dataclass
class RunLog:
    path: Path
    meta: dict[str, Any]
    config: dict[str, Any]
    summary: dict[str, Any]
    episodes: pd.DataFrame
    evaluations: pd.DataFrame
    losses: pd.DataFrame
    model: pd.DataFrame

    @property
    def run_id(self) -> str:
        return str(self.meta["run_id"])


def _records_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    flat = [{"step": r["step"], "virtual_steps": r.get("virtual_steps", 0), **r["values"]} for r in rows]
    return pd.DataFrame(flat)


def read_run(path: str | Path) -> RunLog:
    """The run's metadata and its per-episode, per-evaluation and training records. The
    evaluation trajectories (`read_evaluation_episodes`) and the Foxglove scenes are not
    parsed here: reports never need them."""
    path = Path(path)
    rows: dict[str, list[dict[str, Any]]] = {"/episodes": [], "/evaluations": [], "/losses": [], "/model": []}
    meta: dict[str, Any] = {}
    summary: dict[str, Any] = {}
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            for _, channel, message in reader.iter_messages(topics=list(rows)):
                rows[channel.topic].append(json.loads(message.data))
            for record in reader.iter_metadata():
                if record.name == RUN_METADATA:
                    meta = dict(record.metadata)
                elif record.name == SUMMARY_METADATA:
                    summary = {k: json.loads(v) for k, v in record.metadata.items()}
    except (OSError, ValueError, struct.error, McapError, ZstdError) as error:  # damaged or not MCAP
        raise ReachbenchError(f"{path}: not a readable run log ({error})") from None
    if not meta:
        raise ReachbenchError(f"{path}: has no '{RUN_METADATA}' metadata; not a reachbench run log")
    return RunLog(
        path=path,
        meta=meta,
        config=json.loads(meta["config"]),
        summary=summary,
        episodes=pd.DataFrame(rows["/episodes"]),
        evaluations=pd.DataFrame(rows["/evaluations"]),
        losses=_records_frame(rows["/losses"]),
        model=_records_frame(rows["/model"]),
    )


def read_run_metadata(path: str | Path) -> dict[str, str]:
    """The run's metadata alone (run_id, config, ...), without reading its messages."""
    path = Path(path)
    try:
        with open(path, "rb") as stream:
            for record in make_reader(stream).iter_metadata():
                if record.name == RUN_METADATA:
                    return dict(record.metadata)
    except (OSError, ValueError, struct.error, McapError, ZstdError) as error:
        raise ReachbenchError(f"{path}: not a readable run log ({error})") from None
    raise ReachbenchError(f"{path}: has no '{RUN_METADATA}' metadata; not a reachbench run log")


def read_evaluation_episodes(path: str | Path) -> pd.DataFrame:
    """The episode of every goal of the run's last evaluation, one row each: step,
    goal_index, return, success, reached, final_distance, grip ((horizon + 1) x 3 list)
    and goal."""
    path = Path(path)
    try:
        with open(path, "rb") as stream:
            rows = [json.loads(m.data) for _, _, m in make_reader(stream).iter_messages(topics=[EVALUATION_EPISODES])]
    except (OSError, ValueError, struct.error, McapError, ZstdError) as error:
        raise ReachbenchError(f"{path}: not a readable run log ({error})") from None
    return pd.DataFrame(rows)


def run_columns(config: dict[str, Any]) -> dict[str, Any]:
    """The columns that identify a run in combined frames: algorithm, env, seed, params."""
    columns: dict[str, Any] = {"algorithm": config["algorithm"], "seed": config["seed"]}
    columns.update({f"env.{k}": v for k, v in config["env"].items()})
    columns.update({f"params.{k}": json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in config["params"].items()})
    return columns


def find_logs(paths: Iterable[str | Path]) -> list[Path]:
    """Expand directories to their finished logs; partial files are never read."""
    found: list[Path] = []
    for entry in map(Path, paths):
        if entry.is_dir():
            found.extend(sorted(entry.glob(f"*{FINISHED_SUFFIX}")))
        else:
            found.append(entry)
    return found


@dataclass
class Results:
    runs: pd.DataFrame
    episodes: pd.DataFrame
    evaluations: pd.DataFrame
    losses: pd.DataFrame


def load_results(paths: Iterable[str | Path]) -> Results:
    """Many run logs (files or directories) as one set of frames keyed by `run_id`."""
    runs, frames = [], {"episodes": [], "evaluations": [], "losses": []}
    for path in find_logs(paths):
        log = read_run(path)
        columns = {"run_id": log.run_id, **run_columns(log.config)}
        runs.append(columns)
        for name in frames:
            frame = getattr(log, name)
            if not frame.empty:
                frames[name].append(frame.assign(**columns))
    concat = {k: pd.concat(v, ignore_index=True) if v else pd.DataFrame() for k, v in frames.items()}
    return Results(runs=pd.DataFrame(runs), **concat)
