"""Milliseconds per planning step of MPPI (K=512, H=10, one iteration) beside random
shooting at equal K, on one torch thread, with the default T_phi (2x200 MLP; untrained:
its weights do not change the cost), and the cost of the distance tie-break (sparse cost)."""

from __future__ import annotations

import time

import numpy as np
import torch

from reachbench.benchmarks.common import Row
from reachbench.components.models import DynamicsModel
from reachbench.components.planning import Planner, RandomShooting, make_goal_cost
from reachbench.components.planning.mppi import MPPI
from reachbench.envs import ReachTask

SAMPLES, HORIZON, PLANS = 512, 10, 200


def _ms_per_plan(planner: Planner) -> float:
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(1, 10)).astype(np.float32)
    goal = rng.normal(size=(1, 3)).astype(np.float32)
    planner.reset(1)
    for _ in range(10):
        planner.plan(obs, goal)
    started = time.perf_counter()
    for _ in range(PLANS):
        planner.plan(obs, goal)
    return 1000 * (time.perf_counter() - started) / PLANS


def run() -> list[Row]:
    torch.set_num_threads(1)
    model = DynamicsModel(10, 4, hidden=(200, 200)).eval()
    cost = make_goal_cost(ReachTask("dense"))
    mppi = _ms_per_plan(MPPI(model, cost, 4, samples=SAMPLES, horizon=HORIZON))
    shooting = _ms_per_plan(RandomShooting(model, cost, 4, candidates=SAMPLES, horizon=HORIZON))
    sparse = make_goal_cost(ReachTask("sparse"))
    # Alternated and the fastest of each kept: a loaded machine's noise is larger than the difference.
    untied, tied = (
        min(times)
        for times in zip(
            *(
                (
                    _ms_per_plan(MPPI(model, sparse, 4, samples=SAMPLES, horizon=HORIZON)),
                    _ms_per_plan(MPPI(model, sparse, 4, samples=SAMPLES, horizon=HORIZON, tie_break="distance")),
                )
                for _ in range(3)
            )
        )
    )
    note = f"K=N={SAMPLES}, H={HORIZON}, 1 thread"
    return [
        Row("mppi", "MPPI, 1 iteration", mppi, "ms/plan", note + " (prior: zeros)"),
        Row("mppi", "random shooting, equal K", shooting, "ms/plan", note),
        Row("mppi", "ratio MPPI / random shooting", mppi / shooting, "x", "MPPI adds the final-state rollout"),
        Row(
            "mppi",
            "ratio tie_break distance / none",
            tied / untied,
            "x",
            note + ", sparse cost: the summed distance and the tied weights",
        ),
    ]
