"""`reachbench status`: each run's status in the results directory, and the time left."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from reachbench.cli.common import add_results_flag, load_suites


def print_status(plan, store: Any) -> None:
    """A line per run; a run with a live partial log (or another host's) shows as `running` and how far it is."""
    from reachbench.store.snapshot import code_version

    suite = plan.suite
    code = code_version()
    print(f"{suite.name} ({suite.path}{', profile ' + suite.profile if suite.profile else ''}): {len(suite.runs)} runs")
    shown: dict[str, str] = {}
    for run in suite.runs:
        config = run.config
        budget = config.budget
        amount = f"{budget.steps} steps" if budget.steps else f"{budget.episodes} episodes"
        status = plan.status[run.run_id]
        # A `missing` run may be in flight on another host, which this host cannot check.
        in_flight = store.in_flight(run.run_id) if status in ("running", "missing") else []
        shown[run.run_id] = "running" if in_flight else status
        detail = "".join(f"  [{f.describe()}]" for f in in_flight)
        snapshot = store.snapshot(run.run_id) if status == "missing" and not in_flight else None
        if snapshot is not None:
            resumes = (
                "`run` resumes from it"
                if snapshot.get("code_version") == code
                else f"of other code ({snapshot.get('code_version')}): `run` starts over"
            )
            detail += f"  [snapshot at step {snapshot.get('real_steps')}, episode {snapshot.get('episodes')}: {resumes}]"
        print(
            f"  {shown[run.run_id]:<8} {run.run_id}  {run.title:<24} {config.env.label():<28} seed={config.seed:<3} {amount}{detail}"
        )
    counts = {s: sum(1 for v in shown.values() if v == s) for s in ("done", "running", "missing", "failed", "corrupt")}
    print("  " + ", ".join(f"{n} {s}" for s, n in counts.items() if n or s not in ("corrupt", "running")))


def cmd_status(args: argparse.Namespace) -> int:
    from reachbench.execution.suite_estimate import cost_estimate
    from reachbench.execution.suite_runner import plan_suite
    from reachbench.store.results_dir import ResultStore

    store = ResultStore(Path(args.results))
    plans = [plan_suite(suite, store) for suite in load_suites(args)]
    for plan in plans:
        print_status(plan, store)
    print(cost_estimate(plans, store, os.cpu_count() or 1, count_in_flight=True))
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `status` subcommand."""
    status = sub.add_parser(
        "status",
        help="show per run of the suites: done / running / missing / failed / corrupt; runs nothing",
        description="Expand the suites and show each run's status in the results directory: done (a finished "
        "log), running (a partial log whose process is alive, or on another host: how far it is, from the "
        "progress file beside it), missing, failed (a failure record) or corrupt (a log that is not a whole MCAP "
        "file). A missing run with a snapshot shows the step it was taken at (the next `run` resumes from "
        "there), and a running run that resumed says from which step. Runs nothing; the estimate of the time "
        "left counts a running run at the part of its budget its progress file says is left (whole where no "
        "progress file says), and a run with a snapshot at the part after it.",
    )
    status.add_argument("suites", nargs="+", metavar="SUITE.yaml")
    status.add_argument("--profile", help="suite profile")
    add_results_flag(status, deprecated_out=True)
    status.set_defaults(handler=cmd_status)
