"""How close the cost model's estimate comes to the wall time it predicts.

A quick-profile-sized suite (the paper rows' algorithms at a few thousand real steps) runs
its seeds 0-1 first: their logs calibrate the model. Then `run`'s estimate for seeds 2-3
(the same run families) on 2 workers is compared with the measured wall time of running
them, the same way `reachbench run` does. The issue's bar: within 30%.
"""

from __future__ import annotations

import io
import tempfile
import time
from pathlib import Path

from reachbench.benchmarks.common import Row
from reachbench.core.suite import load_suite
from reachbench.execution.estimate import CostModel, estimate
from reachbench.execution.executors import LocalProcessExecutor
from reachbench.execution.suite_runner import plan_suite, run_suites
from reachbench.store.results_dir import ResultStore

SUITE = """
name: estimate-accuracy
algorithms:
  - {{name: td3, label: sb3-td3-her, params: {{her: true}}}}
  - {{name: mf-td3, label: mf-td3-her, params: {{her: true}}}}
  - {{name: mbmf-mpc, label: alg2-her, params: {{her: true, virtual_updates: 2}}}}
  - {{name: mpc, label: mpc}}
env: {{reward: sparse, goal: random, horizon: 50}}
seeds: {seeds}
budget: {{steps: 1500}}
evaluation: {{every: 500, episodes: 10}}
"""


def _suite(folder: Path, seeds: list[int]):
    path = folder / f"seeds{seeds[0]}.yaml"
    path.write_text(SUITE.format(seeds=seeds))
    return load_suite(path)


def run() -> list[Row]:
    workers = 2
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        store = ResultStore(folder / "results")
        executor = LocalProcessExecutor(workers)
        run_suites([_suite(folder, [0, 1])], store, executor, out=io.StringIO(), progress=False)
        later = _suite(folder, [2, 3])
        plan = plan_suite(later, store)
        missing = [r.config for r in later.runs if plan.status[r.run_id] == "missing"]
        predicted = estimate(missing, CostModel.from_results(store.root), workers).wall_seconds
        started = time.perf_counter()
        run_suites([later], store, executor, out=io.StringIO(), progress=False)
        actual = time.perf_counter() - started
    return [
        Row(
            "estimate_accuracy",
            "estimated wall, seeds 2-3",
            predicted,
            "s",
            f"{len(missing)} runs on {workers} workers, calibrated on seeds 0-1",
        ),
        Row("estimate_accuracy", "measured wall, seeds 2-3", actual, "s", "run_suites, the same executor"),
        Row("estimate_accuracy", "ratio estimated/measured", predicted / actual, "x", "target within 0.7-1.3"),
    ]
