"""The runs a `run` of planned suites would start, and the estimate of their wall time."""

from __future__ import annotations

from typing import Any

from reachbench.execution.estimate import CostModel, estimate
from reachbench.execution.reference_rates import default_reference
from reachbench.store.results_dir import fraction_done


def missing_configs(plans: list, retry_failed: bool) -> list:
    """The configs of the runs a `run` would start, each run id once."""
    to_run = {"missing", "corrupt", "failed"} if retry_failed else {"missing", "corrupt"}
    return list(
        {run.run_id: run.config for plan in plans for run in plan.suite.runs if plan.status[run.run_id] in to_run}.values()
    )


def cost_estimate(plans: list, store: Any, workers: int, retry_failed: bool = False, count_in_flight: bool = False) -> str:
    """One line: the estimated wall time of the runs `run` would start (each run id once); a
    run with a snapshot counts only the part after it. With `count_in_flight` (for `status`),
    a run in flight counts only the part it has left; a `run` started beside it would
    compute it whole (from its snapshot, if any), so `--dry-run` counts it so."""
    configs = missing_configs(plans, retry_failed)
    done: dict[str, float] = {}
    for config in configs:
        # A `run` resumes a run from its snapshot: only the rest of it is left to do.
        snapshot = store.snapshot(config.run_id)
        fractions = [f for f in [fraction_done(snapshot or {})] if f is not None]
        if count_in_flight:
            fractions += [f for f in (flight.fraction_done() for flight in store.in_flight(config.run_id)) if f is not None]
        if fractions:
            done[config.run_id] = max(fractions)
    return "  " + estimate(configs, CostModel.from_results(store.root, default_reference()), workers, done).describe()
