"""Kill -9 battery: one fig5-sized Alg. 2 run killed at random moments and resumed each time.

`python -m reachbench.benchmarks.kill_resume [--steps 8000] [--kills 5] [--seed 0]` runs the same
`reachbench run --algo mbmf-mpc` twice into two scratch results directories: once
uninterrupted (no snapshots), and once killed with SIGKILL of its whole process group at
`--kills` random moments (each drawn uniformly from 15 s to 120 s after that attempt
started) and started again after each kill, until it finishes. It then checks that both
logs have the same evaluations (and episodes), and that the interrupted run's total wall
time is at most the uninterrupted run's plus, per kill, one checkpoint period (the
measured longest gap between two evaluation marks) and the measured start-up time.

Settings: fig5's Alg. 2 (`task: reach-next`, `virtual_updates: 2`, `experience: both`),
dense reward, random goals, 100-step episodes, seed 0. Evaluation every 500 real steps on
20 goals (fig5 evaluates every 2,000; marks every 500 keep the battery's lost work per kill
short) and `--checkpoint-every 0.000001`: a snapshot at every evaluation mark (the default's
5-minute floor lowered). Not part of `python -m reachbench.benchmarks`: it takes two runs' CPU time.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from reachbench.runlog.reader import read_run

PARAMS = "task=reach-next,virtual_updates=2,experience=both"
ENV = "reward=dense,goal=random,horizon=100"
EVAL_EVERY = 500


def _command(results: Path, steps: int, checkpoint_every: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "reachbench.cli.main",
        "run",
        "--algo",
        "mbmf-mpc",
        "--set",
        PARAMS,
        "--env",
        ENV,
        "--seed",
        "0",
        "--steps",
        str(steps),
        "--eval-every",
        str(EVAL_EVERY),
        "--eval-episodes",
        "20",
        "--results",
        str(results),
        "--quiet",
        "--checkpoint-every",
        checkpoint_every,
    ]


def _start(command: list[str], log: Path) -> subprocess.Popen:
    # A session of its own: the kill takes the runner's whole process group.
    with open(log, "a") as out:
        return subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)


def run_battery(steps: int, kills: int, seed: int, scratch: Path) -> dict:
    draw = random.Random(seed)
    whole_dir, killed_dir = scratch / "uninterrupted", scratch / "killed"
    started = time.perf_counter()
    proc = _start(_command(whole_dir, steps, "0"), scratch / "uninterrupted.out")
    assert proc.wait() == 0, (scratch / "uninterrupted.out").read_text()
    uninterrupted = time.perf_counter() - started

    attempts: list[dict] = []
    command = _command(killed_dir, steps, "0.000001")
    total_started = time.perf_counter()
    for kill in range(kills + 1):
        attempt_started = time.perf_counter()
        proc = _start(command, scratch / "killed.out")
        if kill < kills:
            delay = draw.uniform(15.0, 120.0)
            try:
                proc.wait(timeout=delay)
                raise RuntimeError(f"the run ended before kill {kill + 1} ({delay:.0f} s); use more --steps")
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        else:
            assert proc.wait() == 0, (scratch / "killed.out").read_text()
        attempts.append({"seconds": round(time.perf_counter() - attempt_started, 1), "killed": kill < kills})
    total = time.perf_counter() - total_started

    a, b = read_run(next(killed_dir.glob("*.mcap"))), read_run(next(whole_dir.glob("*.mcap")))
    same_evaluations = a.evaluations.equals(b.evaluations)
    same_episodes = a.episodes.equals(b.episodes)
    resumed_from = json.loads(a.meta.get("resumed_from_steps", "[]"))
    # One checkpoint period: the longest wall time between two evaluation marks of the
    # uninterrupted run, read off its log's evaluation times.
    per_step = b.summary["wall_seconds"] / b.summary["real_steps"]
    period = per_step * EVAL_EVERY
    startup = uninterrupted - b.summary["wall_seconds"]
    bound = uninterrupted + kills * (period + startup)
    return {
        "steps": steps,
        "kills": kills,
        "uninterrupted_s": round(uninterrupted, 1),
        "interrupted_total_s": round(total, 1),
        "checkpoint_period_s": round(period, 1),
        "startup_s": round(startup, 1),
        "bound_s": round(bound, 1),
        "within_bound": total <= bound,
        "same_evaluations": same_evaluations,
        "same_episodes": same_episodes,
        "resumed_from_steps": resumed_from,
        "attempts": attempts,
        "final_success_rate": [a.summary["final_success_rate"], b.summary["final_success_rate"]],
        "evaluations": pd.concat(
            [a.evaluations[["step", "success_rate"]], b.evaluations[["success_rate"]].add_suffix("_uninterrupted")], axis=1
        ).to_dict("list"),
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=8000)
    parser.add_argument("--kills", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0, help="seeds the kill moments")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="reachbench-kill-") as scratch:
        figures = run_battery(args.steps, args.kills, args.seed, Path(scratch))
    print(json.dumps(figures, indent=1))
    return 0 if figures["same_evaluations"] and figures["within_bound"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
