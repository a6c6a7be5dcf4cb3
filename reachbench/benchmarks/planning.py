"""Milliseconds per random-shooting planning step (N=1000, H=10) on one torch thread.

The model is the default T_phi (2x200 MLP over FetchReach's 10-d observation and 4-d
action); its weights do not change the cost, so it is left untrained.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from reachbench.benchmarks.common import Row
from reachbench.components.models import DynamicsModel
from reachbench.components.planning import RandomShooting, make_goal_cost
from reachbench.envs import ReachTask

CANDIDATES, HORIZON, PLANS = 1000, 10, 200


def _ms_per_plan(batch: int) -> float:
    model = DynamicsModel(10, 4, hidden=(200, 200)).eval()
    planner = RandomShooting(model, make_goal_cost(ReachTask("dense")), 4, candidates=CANDIDATES, horizon=HORIZON)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(batch, 10)).astype(np.float32)
    goal = rng.normal(size=(batch, 3)).astype(np.float32)
    for _ in range(10):
        planner.plan(obs, goal)
    plans = max(5, PLANS // batch)
    started = time.perf_counter()
    for _ in range(plans):
        planner.plan(obs, goal)
    return 1000 * (time.perf_counter() - started) / plans


def run() -> list[Row]:
    torch.set_num_threads(1)
    single = _ms_per_plan(1)
    batched = _ms_per_plan(20)
    return [
        Row("planning", "random shooting, 1 env", single, "ms/plan", f"N={CANDIDATES}, H={HORIZON}, 1 thread; target <= 15"),
        Row("planning", "random shooting, 20 envs", batched / 20, "ms/plan/env", "one batched call for 20 envs (evaluation)"),
    ]
