"""The `reachbench` command line. Parses flags and hands off; the work lives elsewhere."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path
from typing import Any, Sequence

import yaml

from reachbench.execution.checkpoint import DEFAULT_CHECKPOINT_EVERY, parse_checkpoint_every
from reachbench.core.errors import ReachbenchError
from reachbench.execution.time_limit import parse_duration
from reachbench.core.validation import check_directory_path

#: `run`'s exit status when a time limit held runs back (EX_TEMPFAIL: call again to go on).
TIME_LIMIT_EXIT = 75


def parse_assignments(text: str, flag: str) -> dict[str, Any]:
    """`a=1,b=[64,64],c=x` -> {'a': 1, 'b': [64, 64], 'c': 'x'}; values parse as YAML scalars/lists."""
    pairs, depth, current = [], 0, ""
    for char in text:
        depth += char in "[{"
        depth -= char in "]}"
        if char == "," and depth == 0:
            pairs.append(current)
            current = ""
        else:
            current += char
    pairs.append(current)
    result: dict[str, Any] = {}
    for pair in filter(None, (p.strip() for p in pairs)):
        key, sep, raw = pair.partition("=")
        if not sep or not key.strip():
            raise ReachbenchError(f"{flag}: expected KEY=VALUE, got {pair!r}")
        try:
            result[key.strip()] = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            raise ReachbenchError(f"{flag}: cannot parse the value of {key.strip()!r}: {raw!r}") from None
    return result


def _checkpoint_every(text: str) -> float | None:
    try:
        return parse_checkpoint_every(text)
    except ReachbenchError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _merge_assignments(values: list[str] | None, flag: str) -> dict[str, Any]:
    merged: dict[str, Any] = {}
    for value in values or []:
        merged.update(parse_assignments(value, flag))
    return merged


def _load_suites(args: argparse.Namespace) -> list:
    """Load and validate suites, their figure and claim declarations included."""
    from reachbench.reports.report_spec import load_declarations
    from reachbench.core.suite import load_suite

    suites = [load_suite(path, args.profile) for path in args.suites]
    for suite in suites:
        load_declarations(suite)
    return suites


def cmd_report(args: argparse.Namespace) -> int:
    from reachbench.reports.report import build_report
    from reachbench.store.results_dir import ResultStore

    suites = _load_suites(args)
    index = build_report(
        suites, ResultStore(Path(args.results)), Path(args.out), pictures=not args.no_pictures,
        link_logs=not args.no_log_links, readme=Path(args.readme) if args.readme else None,
    )
    print(f"report: {index.resolve()}")
    print(f"        {index.with_suffix('.md').resolve()}")
    return 0


# Flags of one mode that the other would silently ignore: (flag, whether it was given).
_SINGLE_RUN_FLAGS = {
    "--algo": lambda a: a.algo is not None, "--set": lambda a: bool(a.set), "--env": lambda a: bool(a.env),
    "--seed": lambda a: a.seed is not None, "--steps": lambda a: a.steps is not None,
    "--eval-every": lambda a: a.eval_every is not None, "--eval-episodes": lambda a: a.eval_episodes is not None,
}
_SUITE_FLAGS = {
    "--profile": lambda a: a.profile is not None, "--jobs": lambda a: a.jobs is not None,
    "--retry-failed": lambda a: a.retry_failed, "--executor": lambda a: a.executor != "local",
    "--address": lambda a: a.address is not None, "--ray-gpus-per-run": lambda a: a.ray_gpus_per_run != 0.0,
}


def _given(flags: dict, args: argparse.Namespace) -> list[str]:
    return [flag for flag, given in flags.items() if given(args)]


def cmd_run(args: argparse.Namespace) -> int:
    if args.suites:
        if misplaced := _given(_SINGLE_RUN_FLAGS, args):
            raise ReachbenchError(f"run: {', '.join(misplaced)} describe a single run; give either suite files or those flags, not both")
        return _run_suites(args)
    if misplaced := _given(_SUITE_FLAGS, args):
        raise ReachbenchError(f"run: {', '.join(misplaced)} apply to suite files only (a single run with --algo runs here, in this process)")
    return _run_single(args)


def _run_suites(args: argparse.Namespace) -> int:
    from reachbench.execution.executors import LocalProcessExecutor
    from reachbench.execution.suite_runner import plan_suite, run_suites
    from reachbench.store.results_dir import ResultStore

    if args.jobs is not None and args.jobs <= 0:
        raise ReachbenchError(f"run: --jobs must be a positive number of worker processes (got {args.jobs})")
    suites = _load_suites(args)  # every file is validated before any run starts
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
            _print_status(plan, store)
        if args.probe:
            _probe_families(plans, store, workers, args.retry_failed)
        print(_cost_estimate(plans, store, workers, args.retry_failed))
        return 0
    if args.executor != "ray":
        print(_cost_estimate([plan_suite(suite, store) for suite in suites], store, workers, args.retry_failed), flush=True)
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
            suites, store, executor, retry_failed=args.retry_failed, progress=not args.quiet, time_limit=time_limit,
            checkpoint_every=args.checkpoint_every,
        )
        failed = [(o.run_id, o.label) for o in report.failed] + [(r.run_id, r.title) for r in report.skipped_failed]
    except KeyboardInterrupt:
        print("reachbench: interrupted; finished logs and snapshots are kept, the next `run` resumes the unfinished runs "
              "from their snapshots (or starts them again)", file=sys.stderr)
        return 130
    if failed:
        print(f"{len(failed)} run(s) failed (details in {store.root}/<run_id>.failed.json; rerun them with --retry-failed):")
        for run_id, label in failed:
            print(f"  {run_id}  {label}")
    # Runs left for later come first: a job script calls again while it gets 75, and the
    # last call, with nothing left, reports the failures.
    if report.deferred:
        return TIME_LIMIT_EXIT
    return 1 if failed else 0


def _print_status(plan, store: Any) -> None:
    """A line per run; a missing run with a live partial log shows as `running` and how far it is."""
    suite = plan.suite
    print(f"{suite.name} ({suite.path}{', profile ' + suite.profile if suite.profile else ''}): {len(suite.runs)} runs")
    shown: dict[str, str] = {}
    for run in suite.runs:
        config = run.config
        budget = config.budget
        amount = f"{budget.steps} steps" if budget.steps else f"{budget.episodes} episodes"
        status = plan.status[run.run_id]
        in_flight = store.in_flight(run.run_id) if status == "missing" else []
        shown[run.run_id] = "running" if in_flight else status
        detail = "".join(f"  [{f.describe()}]" for f in in_flight)
        snapshot = store.snapshot(run.run_id) if status == "missing" and not in_flight else None
        if snapshot is not None:
            detail += f"  [snapshot at step {snapshot.get('real_steps')}, episode {snapshot.get('episodes')}: `run` resumes from it]"
        print(f"  {shown[run.run_id]:<8} {run.run_id}  {run.title:<24} {config.env.label():<28} seed={config.seed:<3} {amount}{detail}")
    counts = {s: sum(1 for v in shown.values() if v == s) for s in ("done", "running", "missing", "failed", "corrupt")}
    print("  " + ", ".join(f"{n} {s}" for s, n in counts.items() if n or s not in ("corrupt", "running")))


def _missing_configs(plans: list, retry_failed: bool) -> list:
    to_run = {"missing", "corrupt", "failed"} if retry_failed else {"missing", "corrupt"}
    return list({run.run_id: run.config for plan in plans for run in plan.suite.runs if plan.status[run.run_id] in to_run}.values())


def _cost_estimate(plans: list, store: Any, workers: int, retry_failed: bool = False, count_in_flight: bool = False) -> str:
    """One line: the estimated wall time of the runs `run` would start (each run id once); a
    run with a snapshot counts only the part after it. With `count_in_flight` (for `status`),
    a run in flight counts only the part it has left; a `run` started beside it would
    compute it whole (from its snapshot, if any), so `--dry-run` counts it so."""
    from reachbench.execution.estimate import CostModel, estimate
    from reachbench.execution.reference_rates import default_reference

    from reachbench.store.results_dir import fraction_done

    configs = _missing_configs(plans, retry_failed)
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


def _probe_families(plans: list, store: Any, workers: int, retry_failed: bool) -> None:
    """Run a short probe of every run family that no finished log prices yet, in parallel, and
    keep each one's rate under `<results>/.probes/` (the probes' own logs are thrown away)."""
    import shutil
    import tempfile

    from reachbench.execution.estimate import CostModel, families_to_probe, probe_config, write_probe
    from reachbench.execution.executors import LocalProcessExecutor, RunOutcome, RunTask
    from reachbench.runlog.reader import read_run

    missing = _missing_configs(plans, retry_failed)
    configs = families_to_probe(missing, CostModel.from_results(store.root))
    missing_ids = {config.run_id for config in missing}
    if not configs:
        print("  every run family is priced already (finished logs or probes)")
        return
    probes = {config.run_id: config for config in map(probe_config, configs)}
    print(f"  probing {len(probes)} run famil{'y' if len(probes) == 1 else 'ies'} without a finished log "
          f"(each at most {max(c.budget.max_steps(c.env.horizon) for c in probes.values())} real steps) on {workers} worker(s)", flush=True)
    tasks = [RunTask(run_id, config.label(), config.model_dump_json()) for run_id, config in probes.items()]

    def on_outcome(outcome: RunOutcome) -> None:
        config = probes[outcome.run_id]
        if not outcome.ok or outcome.log is None:
            last = (outcome.error or "").strip().splitlines()[-1:] or ["unknown error"]
            print(f"  probe FAILED {config.label()}: {last[0]}", flush=True)
            return
        if config.run_id in missing_ids:
            # A run no longer than a probe is its own probe: keep it as the run's finished log
            # (copied under a temporary name, then renamed: a finished log only ever appears whole).
            store.root.mkdir(parents=True, exist_ok=True)
            partial = store.root / f"{config.run_id}.probe-partial"
            shutil.copyfile(outcome.log, partial)
            os.replace(partial, store.log(config.run_id))
            print(f"  probe {config.label()}: the whole run, kept as its log", flush=True)
            return
        rate = write_probe(store.root, config, read_run(Path(outcome.log)).summary)
        print(f"  probe {config.label()}: {1 / rate:.1f} real steps/s" if rate else f"  probe {config.label()}: no rate", flush=True)

    with tempfile.TemporaryDirectory(prefix="reachbench-probes-") as scratch:
        LocalProcessExecutor(workers).run(tasks, Path(scratch), on_outcome)


def cmd_status(args: argparse.Namespace) -> int:
    from reachbench.execution.suite_runner import plan_suite
    from reachbench.store.results_dir import ResultStore

    store = ResultStore(Path(args.results))
    plans = [plan_suite(suite, store) for suite in _load_suites(args)]
    for plan in plans:
        _print_status(plan, store)
    print(_cost_estimate(plans, store, os.cpu_count() or 1, count_in_flight=True))
    return 0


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
        params=_merge_assignments(args.set, "--set"),
        env=_merge_assignments(args.env, "--env"),
        seed=0 if args.seed is None else args.seed,
        budget={"steps": args.steps},
        evaluation={"every": 500 if args.eval_every is None else args.eval_every,
                    "episodes": 20 if args.eval_episodes is None else args.eval_episodes},
        where="run",
    )
    store = ResultStore(Path(args.results))
    status = store.status(config.run_id)
    if args.dry_run:
        print(f"  {status:<8} {config.run_id}  {config.label()}  {args.steps} steps")
        return 0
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


def cmd_algorithms(args: argparse.Namespace) -> int:
    from reachbench.core.algorithm_registry import load_all

    loaded, problems = load_all()
    for name, cls in sorted(loaded.items()):
        doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
        print(f"{name}: {doc}")
        for field_name, info in cls.Config.model_fields.items():
            annotation = getattr(info.annotation, "__name__", str(info.annotation)).replace("typing.", "")
            note = f"  # {info.description}" if info.description else ""
            print(f"    {field_name}: {annotation} = {info.get_default(call_default_factory=True)!r}{note}")
    for problem in problems:
        print(f"{problem.name}: BROKEN: {problem.reason}")
    return 1 if problems and not loaded else 0


def cmd_new_algorithm(args: argparse.Namespace) -> int:
    from reachbench.cli.scaffold import write_plugin_skeleton

    root = write_plugin_skeleton(args.name, Path(args.dir))
    print(f"wrote {root}")
    print(f"install it with `pip install -e {root}`, then run `pytest {root / 'tests'}`")
    return 0


def _storage(args: argparse.Namespace, study) -> str:  # type: ignore[no-untyped-def]
    from reachbench.tuning.optimize import default_storage

    return args.storage or default_storage(study, Path(args.results))


def cmd_tune(args: argparse.Namespace) -> int:
    from optuna.trial import TrialState

    from reachbench.tuning.optimize import tune
    from reachbench.tuning.study_spec import load_study

    if args.trials <= 0 or args.workers <= 0:
        raise ReachbenchError(f"tune: --trials and --workers must be positive (got {args.trials}, {args.workers})")
    study = load_study(args.study)
    storage = _storage(args, study)
    result = tune(study, storage, Path(args.results), args.trials, args.workers)
    for trial in result.get_trials(deepcopy=False):
        value = f"{trial.value:.4g}" if trial.value is not None else "-"
        scores = trial.user_attrs.get("seed_scores", {})
        print(f"trial {trial.number:>3} {trial.state.name.lower():<8} value={value:<8} seeds={len(scores)}/{len(study.file.seeds)} {trial.params}")
    complete = result.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if complete:
        print(f"best: trial {result.best_trial.number} value {result.best_value:.4g} {result.best_params}")
    print(f"storage: {storage}")
    return 0


def cmd_tune_report(args: argparse.Namespace) -> int:
    from reachbench.tuning.optimize import open_study
    from reachbench.tuning.report import write_tune_report
    from reachbench.tuning.study_spec import load_study

    study = load_study(args.study)
    out = Path(args.out or f"reports/tune/{study.name}")
    written = write_tune_report(study, open_study(study, _storage(args, study)), out)
    print(f"report: {written[0].resolve()}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from reachbench.reports.compare import compare, describe, parse_margins

    margins = parse_margins(args.margin or [])
    comparison = compare(Path(args.a), Path(args.b), _load_suites(args), margins)
    print("\n".join(describe(comparison)))
    return 0 if comparison.consistent else 1


def cmd_reference_new(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import new_logs, repository_root

    print(new_logs(repository_root(Path.cwd()), Path(args.logs).resolve()))
    return 0


def cmd_reference_pull(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import pull

    print(pull(Path(args.logs), args.source, Path.cwd()))
    return 0


def cmd_reference_verify(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import verify

    logs, manifest = Path(args.logs), Path(args.manifest)
    check = verify(logs, manifest)
    print("\n".join(check.describe(logs, manifest)))
    return 0 if check.ok else 1


def cmd_reference_save(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import repository_root, save

    print(save(repository_root(Path.cwd()), Path(args.logs).resolve(), args.message))
    return 0


def cmd_reference_pack(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import pack

    print(pack(Path(args.logs), Path(args.archive), Path(args.manifest)))
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    from reachbench.cli.file_schemas import schema_text  # the report's models: imported only when asked for

    print(schema_text(args.kind), end="")
    return 0


def version_text() -> str:
    """The installed package version and the git commit of the code (when it is a checkout)."""
    from importlib.metadata import PackageNotFoundError, version

    from reachbench.core.provenance import git_commit

    try:
        installed = version("reachbench")
    except PackageNotFoundError:
        installed = "(not installed)"
    commit = git_commit()
    return f"reachbench {installed}" + ("" if commit == "unknown" else f" (commit {commit})")


class _VersionAction(argparse.Action):
    """`--version`, computed only when asked for: finding the commit runs git."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        print(version_text())
        parser.exit()


class _DeprecatedResultsAlias(argparse.Action):
    """The old `--out` of `run` and `status`: still sets the results directory, with a
    warning; `--out` now names outputs only (report directories)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, *args: Any) -> None:
        print(f"reachbench: warning: {parser.prog} --out is deprecated; use --results", file=sys.stderr)
        setattr(namespace, self.dest, values)


#: The report's log manifest, from the repository's root (`reference verify`, `pack`).
MANIFEST_PATH = Path("reports/paper/data/logs.csv")
#: Flags naming a directory a command creates or writes into, by their dest.
DIRECTORY_FLAGS = {"results": "--results", "out": "--out", "dir": "--dir"}


RESULTS_HELP = "results directory holding the run logs (default: results)"


def _add_results_flag(parser: argparse.ArgumentParser, deprecated_out: bool = False) -> None:
    parser.add_argument("--results", default="results", help=RESULTS_HELP)
    if deprecated_out:
        parser.add_argument("--out", dest="results", action=_DeprecatedResultsAlias, help=argparse.SUPPRESS)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reachbench",
        description="Benchmark harness for goal-conditioned reaching (FetchReach), replicating "
        "'Model-based RL with DDPG for Arbitrarily Positional Reaching'. Every command that "
        "runs or reports the runs of suites or studies takes --results DIR; --out names outputs only; "
        "compare and reference take their directories as arguments.",
    )
    parser.add_argument("--version", action=_VersionAction, help="print the version and git commit, and exit")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser(
        "run",
        help="run suite files, or one algorithm on one env spec and seed; one MCAP log per run",
        description="`reachbench run SUITE.yaml...` runs every missing run of the suites in parallel; "
        "`reachbench run --algo NAME ...` runs one run. Either way a run that was interrupted (Ctrl-C, a kill, "
        "a lost node) resumes from its last snapshot (--checkpoint-every) and ends with the same log.",
    )
    run.add_argument("suites", nargs="*", metavar="SUITE.yaml", help="suite files to run")
    run.add_argument("--profile", help="suite profile overriding seeds and budgets (e.g. quick, paper)")
    run.add_argument("--jobs", type=int, help="parallel worker processes (default: number of cores)")
    run.add_argument("--dry-run", action="store_true", help="print the expanded runs and their status; run nothing")
    run.add_argument(
        "--probe", action="store_true",
        help="with --dry-run: first run a short probe (up to 2000 real steps) of each run family that no finished log prices, to calibrate the estimate",
    )
    run.add_argument("--retry-failed", action="store_true", help="rerun only the runs that failed before")
    run.add_argument("--executor", choices=["local", "ray"], default="local",
                     help="where suite runs execute: a local process pool (default) or a Ray cluster")
    run.add_argument("--address", help="Ray cluster address: auto, HOST:PORT or ray://HOST:PORT (default: a new local Ray)")
    run.add_argument("--ray-gpus-per-run", type=float, default=0.0, help="GPUs (or a fraction) per run on Ray (default 0)")
    run.add_argument("--algo", help="algorithm name (see `reachbench algorithms`)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE[,...]", help="algorithm params, e.g. her=true")
    run.add_argument("--env", action="append", metavar="KEY=VALUE[,...]",
                     help="env spec: sim=mujoco|pybullet, reward=sparse|dense, goal=random|fixed, horizon=N")
    run.add_argument("--seed", type=int, help="run seed (default 0)")
    run.add_argument("--steps", type=int, help="budget in real env steps")
    run.add_argument("--eval-every", type=int, help="real steps between evaluations (default 500; 0: start and end only)")
    run.add_argument("--eval-episodes", type=int, help="evaluation goals (default 20)")
    _add_results_flag(run, deprecated_out=True)
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--checkpoint-every", metavar="DURATION", type=_checkpoint_every, default=DEFAULT_CHECKPOINT_EVERY,
        help="while a run trains it writes a snapshot beside its partial log (<results>/<run_id>.snapshot: networks, "
        "optimisers, replay buffers, generators, the log so far) at the first evaluation mark DURATION after the "
        "last one (seconds or e.g. 5m, 1h; default 5m; 0: no snapshots). `run` resumes every unfinished run "
        "that has a snapshot from it, and the log ends as the uninterrupted run's would (wall times aside); a "
        "snapshot of other code, another config or a damaged file is refused with its reason and the run starts "
        "from zero. A finished run's snapshot is deleted",
    )
    run.add_argument(
        "--time-limit", metavar="DURATION",
        help="start a run only if the cost model expects it to end within DURATION from now (e.g. 2h30m, 90m, "
        f"5400); the others stay missing for the next call, and the exit status is then {TIME_LIMIT_EXIT} (even "
        "if some run failed: the last call, with nothing held back, reports failures with 1)",
    )
    run.set_defaults(handler=cmd_run)

    status = sub.add_parser(
        "status", help="show per run of the suites: done / running / missing / failed / corrupt; runs nothing",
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
    _add_results_flag(status, deprecated_out=True)
    status.set_defaults(handler=cmd_status)

    report = sub.add_parser(
        "report", help="render every declared figure, table and claim verdict of the suites from their run logs",
        description="Read the suites' run logs and write index.html and index.md with every declared figure, "
        "its table and the verdict of each claim; missing runs are counted and named, never dropped.",
    )
    report.add_argument("suites", nargs="+", metavar="SUITE.yaml")
    report.add_argument("--profile", help="suite profile the runs were made with")
    _add_results_flag(report)
    report.add_argument("--out", default="reports/latest", help="output directory (default: reports/latest)")
    report.add_argument(
        "--no-pictures", action="store_true",
        help="leave out the rendered pictures of each curve's final policy (rendering takes seconds per curve)",
    )
    report.add_argument(
        "--no-log-links", action="store_true",
        help="name each run's MCAP log by its id instead of linking it (for a report kept without its logs, "
        "such as one committed to a repository; data/logs.csv gives every log's sha256 either way)",
    )
    report.add_argument(
        "--readme", metavar="README.md",
        help="also write the claims table (\"Does it replicate?\") into this file, between the lines "
        "<!-- replication-table:start --> and <!-- replication-table:end -->, its links relative to the file",
    )
    report.set_defaults(handler=cmd_report)

    tune_parser = sub.add_parser(
        "tune", help="run or resume an optuna study declared in a study file",
        description="Run (or resume) the optuna study of STUDY.yaml until it holds --trials finished trials. "
        "Each trial runs its params on every seed of the study (ordinary runs, logs reused); the pruner may "
        "stop it at any evaluation mark.",
    )
    tune_parser.add_argument("study", metavar="STUDY.yaml")
    tune_parser.add_argument("--trials", type=int, default=20, help="finished trials the study should hold (default 20)")
    tune_parser.add_argument("--storage", help="optuna storage URL, e.g. postgresql://user@host/db (default: a journal file in results/tune/)")
    tune_parser.add_argument("--workers", type=int, default=1, help="parallel trial worker processes (default 1)")
    _add_results_flag(tune_parser)
    tune_parser.set_defaults(handler=cmd_tune)

    tune_report = sub.add_parser(
        "tune-report", help="best params, history, importances, slices and a suite snippet of a study",
        description="Write the study's best params with their per-seed scores, its optimization history, "
        "parameter importances and slices, and best_suite.yaml comparing best and base params on fresh seeds.",
    )
    tune_report.add_argument("study", metavar="STUDY.yaml")
    tune_report.add_argument("--storage", help="optuna storage URL (default: the study's journal file in results/tune/)")
    _add_results_flag(tune_report)
    tune_report.add_argument("--out", help="output directory (default: reports/tune/<study>)")
    tune_report.set_defaults(handler=cmd_tune_report)

    new = sub.add_parser(
        "new-algorithm", help="write a ready-to-install plugin package skeleton for a new algorithm",
        description="Write a plugin package for algorithm NAME: a pyproject with the reachbench.algorithms "
        "entry point, the algorithm class with a typed config, and a test (see docs/plugins.md).",
    )
    new.add_argument("name", help="algorithm name as used in suites, e.g. my-algo")
    new.add_argument("--dir", default=".", help="parent directory of the new package (default: .)")
    new.set_defaults(handler=cmd_new_algorithm)

    compare_parser = sub.add_parser(
        "compare", help="compare two results directories over the same suites (a rerun against the reference)",
        description="Compare the run logs of results directory B with those of A (the reference) over the same "
        "suites. A seeded run repeats bit for bit only on the same kind of CPU, so per run family (the same config "
        "but the seed) with logs in both, each per-run metric of the figures' tables and the claims' primary "
        "endpoints is compared over seeds: consistent when the values are equal seed by seed, or when the 90% "
        "Welch t interval of mean(B) - mean(A) lies within +-margin (two one-sided tests at 5%). Each claim's "
        "verdict is evaluated on A and on B (B's logs where it has them, A's elsewhere). Exits 1 on any "
        "inconsistent metric, changed verdict or log that records another config than its name's.",
    )
    compare_parser.add_argument("a", metavar="A", help="the reference results directory")
    compare_parser.add_argument("b", metavar="B", help="the results directory to compare with it (e.g. a rerun of some of its runs)")
    compare_parser.add_argument("suites", nargs="+", metavar="SUITE.yaml")
    compare_parser.add_argument("--profile", help="suite profile the runs were made with")
    compare_parser.add_argument(
        "--margin", action="append", metavar="METRIC=VALUE",
        help="equivalence margin of a metric, e.g. final_eval_success=0.1: in the metric's units for success-type "
        "metrics (default 0.15), a fraction of |mean of A| for the others, returns and real steps (default 0.2)",
    )
    compare_parser.set_defaults(handler=cmd_compare)

    reference = sub.add_parser(
        "reference", help="the reference replication's logs: pull, verify, save, pack",
        description="The reference replication's run logs live on the branch reference-logs, recorded in main's "
        "history (never in its tree), and can travel as an archive (docs/reference.md). `pull` lays them out in "
        "a directory, `verify` checks them against the report's manifest, `save` commits new logs and records "
        "them on main, `pack` writes the archive to publish, `new` starts the logs of a new replication.",
    )
    reference_sub = reference.add_subparsers(dest="reference_command", required=True)
    pull = reference_sub.add_parser(
        "pull", help="lay the reference logs out in DIR",
        description="Lay the reference logs out in DIR. By default from the repository's history: the branch "
        "reference-logs, or else main's newest 'reference-logs: ' merge, as a git worktree at DIR (a shallow "
        "clone lacks that history: `git fetch --unshallow` it). With --from: a directory of .mcap logs, a .tar, "
        ".tar.gz or .zip archive of them (as `pack` writes), or an http(s):// URL of such an archive, downloaded. "
        "A log already in DIR with other bytes is never overwritten.",
    )
    pull.add_argument("logs", metavar="DIR")
    pull.add_argument("--from", dest="source", metavar="SOURCE", help="a directory of logs, an archive, or an http(s) URL of one")
    pull.set_defaults(handler=cmd_reference_pull)
    verify = reference_sub.add_parser(
        "verify", help="check DIR's logs against the sha256 the report's manifest lists",
        description="Check every log that the manifest lists as done against the sha256 of DIR/<run_id>.mcap and "
        "print how many are verified, missing and mismatched (naming them). Exits 1 on any missing or mismatched log.",
    )
    verify.add_argument("logs", metavar="DIR")
    verify.add_argument("--manifest", metavar="CSV", default=str(MANIFEST_PATH),
                        help=f"the log manifest, a report's data/logs.csv (default: {MANIFEST_PATH})")
    verify.set_defaults(handler=cmd_reference_verify)
    save_parser = reference_sub.add_parser(
        "save", help="commit DIR's finished logs on the branch and record it on main",
        description="Commit the finished logs of DIR, the worktree of the branch reference-logs (partial logs, "
        "progress files and snapshots are left out), then record the branch on main as the second parent of a "
        "merge that keeps main's tree (git merge -s ours). Run it from a checkout of main.",
    )
    save_parser.add_argument("logs", metavar="DIR")
    save_parser.add_argument("message", metavar="MESSAGE", help="what ran, e.g. 'fig2: 12 runs done'")
    save_parser.set_defaults(handler=cmd_reference_save)
    pack_parser = reference_sub.add_parser(
        "pack", help="write a .tar.gz of DIR's finished logs and the manifest, to publish",
        description="Write ARCHIVE (.tar.gz): every finished log of DIR and the manifest as logs.csv, under a folder "
        "reference-logs/, the same bytes for the same logs. Refused unless every log the manifest lists is in DIR "
        "with its sha256. `pull --from ARCHIVE` (or its URL) lays it out again.",
    )
    pack_parser.add_argument("logs", metavar="DIR")
    pack_parser.add_argument("archive", metavar="ARCHIVE")
    pack_parser.add_argument("--manifest", metavar="CSV", default=str(MANIFEST_PATH),
                             help=f"the log manifest to check against and include (default: {MANIFEST_PATH})")
    pack_parser.set_defaults(handler=cmd_reference_pack)
    new_parser = reference_sub.add_parser(
        "new", help="start the logs of a new replication: an empty branch, its worktree at DIR",
        description="Start the logs of a new replication: an empty orphan branch reference-logs with a .gitignore "
        "that keeps unfinished logs out, and its worktree at DIR. Refused where the logs exist already.",
    )
    new_parser.add_argument("logs", metavar="DIR")
    new_parser.set_defaults(handler=cmd_reference_new)

    algos = sub.add_parser(
        "algorithms", help="list registered algorithms with their config fields and defaults",
        description="List every algorithm registered through the reachbench.algorithms entry points, with "
        "each config field's type and default; a plugin that fails to load is listed as BROKEN with the reason.",
    )
    algos.set_defaults(handler=cmd_algorithms)

    schema = sub.add_parser(
        "schema", help="print the JSON Schema of suite files or study files (for editors)",
        description="Print the JSON Schema of suite files (plain or extending) or of study files, generated from "
        "the models that validate them. The repository keeps them as schemas/suite.schema.json and "
        "schemas/study.schema.json, for editors with a YAML language server (docs/suites.md says how).",
    )
    schema.add_argument("kind", choices=["suite", "study"], help="which file's schema")
    schema.set_defaults(handler=cmd_schema)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    args = build_parser().parse_args(argv)
    try:
        for dest, flag in DIRECTORY_FLAGS.items():
            if getattr(args, dest, None):
                check_directory_path(Path(getattr(args, dest)), flag)
        return int(args.handler(args))
    except ReachbenchError as error:
        print(f"reachbench: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reachbench: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`reachbench status | head`): what it wanted it got. Point
        # stdout at /dev/null so that the interpreter's flush at exit does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
