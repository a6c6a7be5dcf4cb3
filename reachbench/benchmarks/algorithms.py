"""Real steps per second of every algorithm row of the paper profile, one torch thread.

Each row is one short run of the row's paper config through the same `execute_run` a
suite uses (evaluation included, two evaluations of 10 goals), into a throwaway results
directory. The budget is long enough for the learners to be updating for most of it
(SB3 learns after 1,000 steps, the model-based rows refit T_phi every iteration). Each row
also reports the rate of the run's second half, past warm-up and learning_starts: its steady
cost. `REACHBENCH_BENCH_STEPS` scales every budget for a quicker look;
`REACHBENCH_BENCH_ROWS=text` keeps only the rows whose name contains `text`.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from mcap.reader import make_reader

from reachbench.benchmarks.common import Row
from reachbench.core.config import resolve_run_config
from reachbench.execution.single_run import execute_run
from reachbench.runlog.schema import SUMMARY_METADATA

# (row, algorithm, params, env, real steps): the paper suites' configs.
ROWS: list[tuple[str, str, dict, dict, int]] = [
    ("SB3 TD3+HER (fig2, sim)", "td3", {"her": True}, {"reward": "sparse", "horizon": 50}, 2000),
    ("SB3 DDPG+HER (fig2)", "ddpg", {"her": True}, {"reward": "sparse", "horizon": 100}, 2000),
    ("SB3 TD3 (fig2, fig3)", "td3", {}, {"reward": "dense", "horizon": 100}, 2000),
    ("mf-td3+HER (fig8, beyond)", "mf-td3", {"her": True}, {"reward": "sparse", "horizon": 50}, 2000),
    (
        "mbmf-mpc paper mode, HER (fig8)",
        "mbmf-mpc",
        {"task": "reach-next", "virtual_updates": 2, "her": True},
        {"reward": "sparse", "horizon": 50},
        1000,
    ),
    (
        "mbmf-mpc paper mode, dense (fig4-6)",
        "mbmf-mpc",
        {"task": "reach-next", "virtual_updates": 2, "experience": "both"},
        {"reward": "dense", "horizon": 100},
        1000,
    ),
    ("mbmf-mppi (fig8)", "mbmf-mppi", {"task": "reach-next", "virtual_updates": 2}, {"reward": "sparse", "horizon": 50}, 1000),
    ("virtual (fig7)", "virtual", {"task": "reach-next", "virtual_start": "reset"}, {"reward": "dense", "horizon": 100}, 1000),
    ("mpc (fig7)", "mpc", {"task": "reach-next"}, {"reward": "dense", "horizon": 100}, 1000),
]


def _summary(log: Path) -> dict[str, float]:
    with open(log, "rb") as stream:
        records = {r.name: r.metadata for r in make_reader(stream).iter_metadata()}
    return {k: json.loads(v) for k, v in records[SUMMARY_METADATA].items()}


def run() -> list[Row]:
    scale = float(os.environ.get("REACHBENCH_BENCH_STEPS", "1"))
    only = os.environ.get("REACHBENCH_BENCH_ROWS", "")
    rows: list[Row] = []
    with tempfile.TemporaryDirectory() as results:
        for name, algorithm, params, env, steps in ROWS:
            if only not in name:
                continue
            budget = max(100, int(steps * scale))
            config = resolve_run_config(
                algorithm,
                params,
                {"goal": "random", **env},
                0,
                {"steps": budget},
                {"every": budget // 2, "episodes": 10},
                where="reachbench.benchmarks.algorithms",
            )
            summary = _summary(execute_run(config, Path(results)))
            rows.append(
                Row(
                    "algorithms",
                    name,
                    float(summary["real_steps_per_second"]),
                    "real steps/s",
                    f"{budget} steps, seed 0, 1 thread",
                )
            )
            if summary.get("second_half_steps"):
                steady = summary["second_half_steps"] / summary["second_half_seconds"]
                rows.append(Row("algorithms", f"{name}, second half", steady, "real steps/s", "its steady rate"))
    return rows
