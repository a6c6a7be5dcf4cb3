"""Wall time of a suite of 4 equal runs with `--jobs 1` vs `--jobs 2` (local process pool)."""

from __future__ import annotations

import io
import tempfile
import time
from pathlib import Path

import yaml

from reachbench.benchmarks.common import Row
from reachbench.core.suite import load_suite
from reachbench.execution.executors import LocalProcessExecutor
from reachbench.execution.suite_runner import run_suite
from reachbench.store.results_dir import ResultStore

SUITE = {
    "name": "bench-parallel",
    "algorithms": [{"name": "td3", "params": {"her": True, "learning_starts": 100, "net_arch": [64, 64]}}],
    "env": {"reward": "sparse"},
    "seeds": [0, 1, 2, 3],
    "budget": {"steps": 600},
    "evaluation": {"every": 0, "episodes": 5},
}


def _wall_seconds(jobs: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "suite.yaml"
        path.write_text(yaml.safe_dump(SUITE))
        started = time.perf_counter()
        report = run_suite(load_suite(path), ResultStore(Path(tmp) / "results"), LocalProcessExecutor(jobs), out=io.StringIO())
        assert len(report.finished) == 4, report.failed
        return time.perf_counter() - started


def run() -> list[Row]:
    one, two = _wall_seconds(1), _wall_seconds(2)
    return [
        Row("suite_parallelism", "4 runs, --jobs 1", one, "s"),
        Row("suite_parallelism", "4 runs, --jobs 2", two, "s"),
        Row("suite_parallelism", "speed-up jobs 2 / jobs 1", one / two, "x", "2 cores"),
    ]
