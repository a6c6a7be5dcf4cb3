"""The runs a `run` of planned suites would start, and the estimate of their wall time."""

from __future__ import annotations

from typing import Any

from reachbench.execution.estimate import CostModel, estimate
from reachbench.execution.reference_rates import default_reference
from reachbench.store.snapshot import code_version


def missing_configs(plans: list, retry_failed: bool, with_running: bool = False) -> list:
    """The configs of the runs a `run` would start, each run id once (with `with_running`,
    also those another process of this host runs, which `run` leaves to it)."""
    to_run = {"missing", "corrupt", "failed"} if retry_failed else {"missing", "corrupt"}
    to_run |= {"running"} if with_running else set()
    return list(
        {run.run_id: run.config for plan in plans for run in plan.suite.runs if plan.status[run.run_id] in to_run}.values()
    )


def cost_estimate(plans: list, store: Any, workers: int, retry_failed: bool = False, count_in_flight: bool = False) -> str:
    """One line: the estimated wall time of the runs `run` would start (each run id once); a
    run with a snapshot of this code counts only the part after it. With `count_in_flight` (for `status`),
    a run in flight counts too, at the part it has left. `--dry-run` counts what a `run`
    would start: not a run another process of this host runs, and a run in flight on another
    host whole (from its snapshot, if any), since this host cannot tell it is alive."""
    configs = missing_configs(plans, retry_failed, with_running=count_in_flight)
    done: dict[str, float] = {}
    code = code_version()
    for config in configs:
        # A `run` resumes a run from its snapshot: only the rest of it is left to do.
        fractions = [f for f in [store.snapshot_done(config.run_id, code)] if f is not None]
        if count_in_flight:
            fractions += [f for f in (flight.fraction_done() for flight in store.in_flight(config.run_id)) if f is not None]
        if fractions:
            done[config.run_id] = max(fractions)
    return "  " + estimate(configs, CostModel.from_results(store.root, default_reference()), workers, done).describe()
