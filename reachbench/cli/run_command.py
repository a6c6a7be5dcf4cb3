"""`reachbench run`: suites in parallel, or one run in this process."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from reachbench.cli.common import (
    TIME_LIMIT_EXIT,
    add_results_flag,
    checkpoint_every_flag,
    load_suites,
    merge_assignments,
)
from reachbench.cli.status_command import print_status
from reachbench.core.errors import ReachbenchError
from reachbench.execution.checkpoint import DEFAULT_CHECKPOINT_EVERY
from reachbench.execution.time_limit import parse_duration

# Flags of one mode that the other would silently ignore: (flag, whether it was given).
_SINGLE_RUN_FLAGS = {
    "--algo": lambda a: a.algo is not None,
    "--set": lambda a: bool(a.set),
    "--env": lambda a: bool(a.env),
    "--seed": lambda a: a.seed is not None,
    "--steps": lambda a: a.steps is not None,
    "--eval-every": lambda a: a.eval_every is not None,
    "--eval-episodes": lambda a: a.eval_episodes is not None,
}


_SUITE_FLAGS = {
    "--profile": lambda a: a.profile is not None,
    "--jobs": lambda a: a.jobs is not None,
    "--retry-failed": lambda a: a.retry_failed,
    "--executor": lambda a: a.executor != "local",
    "--address": lambda a: a.address is not None,
    "--ray-gpus-per-run": lambda a: a.ray_gpus_per_run != 0.0,
}


def _given(flags: dict, args: argparse.Namespace) -> list[str]:
    return [flag for flag, given in flags.items() if given(args)]


def cmd_run(args: argparse.Namespace) -> int:
    if args.suites:
        if misplaced := _given(_SINGLE_RUN_FLAGS, args):
            raise ReachbenchError(
                f"run: {', '.join(misplaced)} describe a single run; give either suite files or those flags, not both"
            )
        return _run_suites(args)
    if misplaced := _given(_SUITE_FLAGS, args):
        raise ReachbenchError(
            f"run: {', '.join(misplaced)} apply to suite files only (a single run with --algo runs here, in this process)"
        )
    return _run_single(args)


def _run_suites(args: argparse.Namespace) -> int:
    from reachbench.execution.executors import LocalProcessExecutor
    from reachbench.execution.probes import probe_families
    from reachbench.execution.suite_estimate import cost_estimate
    from reachbench.execution.suite_runner import plan_suite, run_suites
    from reachbench.store.results_dir import ResultStore

    if args.jobs is not None and args.jobs <= 0:
        raise ReachbenchError(f"run: --jobs must be a positive number of worker processes (got {args.jobs})")
    suites = load_suites(args)  # every file is validated before any run starts
    store = ResultStore(Path(args.results))
    workers = args.jobs or os.cpu_count() or 1
    if args.probe and not args.dry_run:
        raise ReachbenchError("run: --probe goes with --dry-run (it prices the runs, it does not run them)")
    time_limit = parse_duration(args.time_limit) if args.time_limit is not None else None
    if time_limit is not None and args.dry_run:
        raise ReachbenchError("run: --time-limit goes with a run, not with --dry-run (which starts nothing)")
    if time_limit is not None and args.executor == "ray":
        raise ReachbenchError("run: --time-limit is for the local executor (Ray is handed every run at once)")
    if args.dry_run:
        plans = [plan_suite(suite, store) for suite in suites]
        for plan in plans:
            print_status(plan, store)
        if args.probe:
            probe_families(plans, store, workers, args.retry_failed)
        print(cost_estimate(plans, store, workers, args.retry_failed))
        return 0
    if args.executor != "ray":
        print(cost_estimate([plan_suite(suite, store) for suite in suites], store, workers, args.retry_failed), flush=True)
    if args.executor == "ray":
        from reachbench.execution.ray_executor import RayExecutor

        if args.jobs is not None:
            raise ReachbenchError("run: --jobs is for the local executor; a Ray cluster's CPUs set the parallelism")
        executor = RayExecutor(args.address, gpus_per_run=args.ray_gpus_per_run)
    else:
        if args.address is not None:
            raise ReachbenchError("run: --address needs --executor ray")
        executor = LocalProcessExecutor(args.jobs)
    try:
        report = run_suites(
            suites,
            store,
            executor,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
            time_limit=time_limit,
            checkpoint_every=args.checkpoint_every,
        )
        failed = [(o.run_id, o.label) for o in report.failed] + [(r.run_id, r.title) for r in report.skipped_failed]
    except KeyboardInterrupt:
        print(
            "reachbench: interrupted; finished logs and snapshots are kept, the next `run` resumes the unfinished runs "
            "from their snapshots (or starts them again)",
            file=sys.stderr,
        )
        return 130
    if failed:
        print(f"{len(failed)} run(s) failed (details in {store.root}/<run_id>.failed.json; rerun them with --retry-failed):")
        for run_id, label in failed:
            print(f"  {run_id}  {label}")
    # Runs left for later come first: a job script calls again while it gets 75, and the
    # last call, with nothing left, reports the failures.
    if report.deferred or report.left_running:
        return TIME_LIMIT_EXIT
    return 1 if failed else 0


def _run_single(args: argparse.Namespace) -> int:
    from reachbench.core.config import resolve_run_config
    from reachbench.execution.single_run import execute_run
    from reachbench.store.results_dir import ResultStore

    if args.algo is None:
        raise ReachbenchError("run: give --algo NAME (see `reachbench algorithms`)")
    if args.steps is None or args.steps <= 0:
        raise ReachbenchError(f"run: --steps must be a positive number of real env steps (got {args.steps})")
    config = resolve_run_config(
        algorithm=args.algo,
        params=merge_assignments(args.set, "--set"),
        env=merge_assignments(args.env, "--env"),
        seed=0 if args.seed is None else args.seed,
        budget={"steps": args.steps},
        evaluation={
            "every": 500 if args.eval_every is None else args.eval_every,
            "episodes": 20 if args.eval_episodes is None else args.eval_episodes,
        },
        where="run",
    )
    store = ResultStore(Path(args.results))
    status = store.status(config.run_id)
    if args.dry_run:
        print(f"  {status:<8} {config.run_id}  {config.label()}  {args.steps} steps")
        return 0
    if status == "running":
        owners = ", ".join(f"pid {f.pid}@{f.host}" for f in store.in_flight(config.run_id))
        print(
            f"{config.label()} (run id {config.run_id}) is being run by {owners} on this host: left to it "
            "(the next `run` after it ends finds it done, or resumes it from its snapshot)",
            file=sys.stderr,
        )
        return TIME_LIMIT_EXIT
    if status == "done":
        print(f"{config.label()}: already done (run id {config.run_id}); nothing to run")
        path = store.log(config.run_id)
    else:
        if status == "corrupt":
            print(f"{store.log(config.run_id)} is not a whole MCAP file; moved to {store.set_aside(config.run_id)}")
        path = execute_run(config, store.root, progress=not args.quiet, checkpoint_every=args.checkpoint_every)
    from reachbench.runlog.reader import read_run

    log = read_run(path)
    final = log.evaluations.iloc[-1]
    print(f"{config.label()}: final evaluation success {final.success_rate:.2f} after {final.step} real steps")
    print(f"log: {path}")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `run` subcommand."""
    run = sub.add_parser(
        "run",
        help="run suite files, or one algorithm on one env spec and seed; one MCAP log per run",
        description="`reachbench run SUITE.yaml...` runs every missing run of the suites in parallel; "
        "`reachbench run --algo NAME ...` runs one run. Either way a run that was interrupted (Ctrl-C, a kill, "
        "a lost node) resumes from its last snapshot (--checkpoint-every) and ends with the same log. A run that "
        f"another live process of this host is running is left to it, and the exit status is then {TIME_LIMIT_EXIT}.",
    )
    run.add_argument("suites", nargs="*", metavar="SUITE.yaml", help="suite files to run")
    run.add_argument("--profile", help="suite profile overriding seeds and budgets (e.g. quick, paper)")
    run.add_argument("--jobs", type=int, help="parallel worker processes (default: number of cores)")
    run.add_argument("--dry-run", action="store_true", help="print the expanded runs and their status; run nothing")
    run.add_argument(
        "--probe",
        action="store_true",
        help="with --dry-run: first run a short probe (up to 2000 real steps) of each run family that no finished log prices, to calibrate the estimate",
    )
    run.add_argument("--retry-failed", action="store_true", help="rerun only the runs that failed before")
    run.add_argument(
        "--executor",
        choices=["local", "ray"],
        default="local",
        help="where suite runs execute: a local process pool (default) or a Ray cluster",
    )
    run.add_argument("--address", help="Ray cluster address: auto, HOST:PORT or ray://HOST:PORT (default: a new local Ray)")
    run.add_argument("--ray-gpus-per-run", type=float, default=0.0, help="GPUs (or a fraction) per run on Ray (default 0)")
    run.add_argument("--algo", help="algorithm name (see `reachbench algorithms`)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE[,...]", help="algorithm params, e.g. her=true")
    run.add_argument(
        "--env",
        action="append",
        metavar="KEY=VALUE[,...]",
        help="env spec: sim=mujoco|pybullet, reward=sparse|dense, goal=random|fixed, horizon=N",
    )
    run.add_argument("--seed", type=int, help="run seed (default 0)")
    run.add_argument("--steps", type=int, help="budget in real env steps")
    run.add_argument("--eval-every", type=int, help="real steps between evaluations (default 500; 0: start and end only)")
    run.add_argument("--eval-episodes", type=int, help="evaluation goals (default 20)")
    add_results_flag(run, deprecated_out=True)
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--checkpoint-every",
        metavar="DURATION",
        type=checkpoint_every_flag,
        default=DEFAULT_CHECKPOINT_EVERY,
        help="while a run trains it writes a snapshot beside its partial log (<results>/<run_id>.snapshot: networks, "
        "optimisers, replay buffers, generators, the log so far) at the first evaluation mark DURATION after the "
        "last one (seconds or e.g. 5m, 1h; default 5m; 0: no snapshots). `run` resumes every unfinished run "
        "that has a snapshot from it, and the log ends as the uninterrupted run's would (wall times aside); a "
        "snapshot of other code, another config or a damaged file is refused with its reason and the run starts "
        "from zero. A finished run's snapshot is deleted",
    )
    run.add_argument(
        "--time-limit",
        metavar="DURATION",
        help="start a run only if the cost model expects it to end within DURATION from now (e.g. 2h30m, 90m, "
        f"5400); the others stay missing for the next call, and the exit status is then {TIME_LIMIT_EXIT} (even "
        "if some run failed: the last call, with nothing held back, reports failures with 1)",
    )
    run.set_defaults(handler=cmd_run)
