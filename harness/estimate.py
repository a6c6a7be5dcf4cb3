"""What the missing runs of a suite will cost before anyone pays for them.

The cost model is calibrated on this machine: the wall time and real steps recorded in the
summary of every finished log in the results directory, as seconds per real step per
algorithm (per simulator where logs of both exist). A missing run costs its budget's upper
bound on real steps times that rate; runs are packed onto the workers longest first.
"""

from __future__ import annotations

import heapq
import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from mcap.reader import make_reader

from harness.config import RunConfig
from harness.runlog.schema import RUN_METADATA, SUMMARY_METADATA
from harness.runlog.writer import FINISHED_SUFFIX


def _keys(algorithm: str, sim: str) -> tuple[str, str]:
    """The cost keys of a run, most specific first."""
    return f"{algorithm}@{sim}", algorithm


def _log_cost(path: Path) -> tuple[str, str, float] | None:
    """(algorithm, simulator, seconds per real step) from a finished log's metadata, if it says."""
    try:
        with open(path, "rb") as stream:
            records = {r.name: r.metadata for r in make_reader(stream).iter_metadata()}
        config = json.loads(records[RUN_METADATA]["config"])
        summary = {k: json.loads(v) for k, v in records[SUMMARY_METADATA].items()}
        steps, seconds = float(summary["real_steps"]), float(summary["wall_seconds"])
    except Exception:  # damaged, foreign or pre-summary logs simply do not calibrate
        return None
    if steps <= 0 or seconds <= 0:
        return None
    return str(config["algorithm"]), str(config["env"]["sim"]), seconds / steps


@dataclass(frozen=True)
class CostModel:
    """Median seconds per real step by cost key, with how many finished logs gave each."""

    seconds_per_step: dict[str, float] = field(default_factory=dict)
    logs: dict[str, int] = field(default_factory=dict)

    @classmethod
    def from_results(cls, root: Path) -> "CostModel":
        rates: dict[str, list[float]] = {}
        for path in sorted(Path(root).glob(f"*{FINISHED_SUFFIX}")):
            cost = _log_cost(path)
            if cost is None:
                continue
            algorithm, sim, rate = cost
            for key in _keys(algorithm, sim):
                rates.setdefault(key, []).append(rate)
        return cls({k: statistics.median(v) for k, v in rates.items()}, {k: len(v) for k, v in rates.items()})

    def run_seconds(self, config: RunConfig) -> float | None:
        """Estimated wall time of one run, or None when no finished log of its algorithm exists."""
        for key in _keys(config.algorithm, config.env.sim):
            if key in self.seconds_per_step:
                return self.seconds_per_step[key] * config.budget.max_steps(config.env.horizon)
        return None


def pack_onto_workers(durations: Iterable[float], workers: int) -> float:
    """Wall time of running `durations` on `workers` parallel workers, longest first, each
    run going to the worker that frees up first."""
    if workers <= 0:
        raise ValueError(f"workers must be positive (got {workers})")
    loads = [0.0] * workers
    for duration in sorted(durations, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + duration)
    return max(loads)


@dataclass(frozen=True)
class Estimate:
    runs: int
    wall_seconds: float
    workers: int
    without_data: tuple[str, ...]
    calibration_logs: int

    def describe(self) -> str:
        if self.runs == 0:
            return "nothing to run"
        hours, rest = divmod(int(round(self.wall_seconds)), 3600)
        text = f"estimated wall time of {self.runs} missing run(s) on {self.workers} worker(s): {hours} h {rest // 60:02d} min"
        text += f" (from {self.calibration_logs} finished log(s) on this machine"
        if self.without_data:
            text += f"; no finished run yet of {', '.join(self.without_data)}, not counted"
        return text + ")"


def estimate(configs: Iterable[RunConfig], model: CostModel, workers: int) -> Estimate:
    """The wall time of the given (missing) runs; algorithms without calibration are named."""
    configs = list(configs)
    durations, unknown = [], set()
    for config in configs:
        seconds = model.run_seconds(config)
        if seconds is None:
            unknown.add(config.algorithm)
        else:
            durations.append(seconds)
    wall = pack_onto_workers(durations, workers) if durations else 0.0
    calibration = sum(n for key, n in model.logs.items() if "@" not in key)
    return Estimate(len(configs), wall, workers, tuple(sorted(unknown)), calibration)
