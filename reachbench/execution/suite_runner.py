"""Running a suite: which runs are done, missing or failed, and executing the rest."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TextIO

from tqdm import tqdm

from reachbench.core.suite import Suite, SuiteRun
from reachbench.execution.checkpoint import DEFAULT_CHECKPOINT_EVERY
from reachbench.execution.estimate import CostModel
from reachbench.execution.executors import Executor, RunOutcome, RunTask
from reachbench.execution.progress import SuiteProgress, clock_text
from reachbench.execution.time_limit import TimeLimit
from reachbench.runlog.files import FINISHED_SUFFIX
from reachbench.store.results_dir import ResultStore, RunStatus
from reachbench.store.snapshot import code_version


@dataclass
class SuitePlan:
    suite: Suite
    status: dict[str, RunStatus]

    def runs_with(self, status: RunStatus) -> list[SuiteRun]:
        return [run for run in self.suite.runs if self.status[run.run_id] == status]


def plan_suite(suite: Suite, store: ResultStore) -> SuitePlan:
    return SuitePlan(suite, {run.run_id: store.status(run.run_id) for run in suite.runs})


@dataclass
class SuiteReport:
    started: list[str] = field(default_factory=list)
    finished: list[str] = field(default_factory=list)
    failed: list[RunOutcome] = field(default_factory=list)
    skipped_failed: list[SuiteRun] = field(default_factory=list)
    deferred: list[str] = field(default_factory=list)  # not started: they would not end within the time limit
    left_running: list[str] = field(default_factory=list)  # not started: another process of this host runs them
    progress: SuiteProgress | None = None  # the bar's accounting, None when nothing ran


def run_suite(
    suite: Suite,
    store: ResultStore,
    executor: Executor,
    retry_failed: bool = False,
    out: TextIO | None = None,
    progress: bool = True,
) -> SuiteReport:
    return run_suites([suite], store, executor, retry_failed, out, progress)


def run_suites(
    suites: list[Suite],
    store: ResultStore,
    executor: Executor,
    retry_failed: bool = False,
    out: TextIO | None = None,
    progress: bool = True,
    time_limit: float | None = None,
    checkpoint_every: float | None = DEFAULT_CHECKPOINT_EVERY,
) -> SuiteReport:
    """Run every missing run of the suites (or, with `retry_failed`, only the failed ones).

    The suites' runs are pooled, so a run shared by two suites runs once and the workers
    stay busy across suite boundaries. With `progress`, one bar counts the real steps of
    all the runs (as workers report them; a run that ends short of its budget's upper bound
    is credited the rest) with tqdm's rate-based ETA, the runs ended and the cost model's
    estimate of the time left; each ended run gets a line either way.

    With `time_limit` (seconds from now), a run starts only if the cost model, re-read from
    the finished logs at each start, expects it to end within the time left
    (`reachbench.execution.time_limit`); the others stay missing and are listed in `deferred`.

    A missing run with a valid snapshot in the store resumes from it; the runs write
    snapshots every `checkpoint_every` seconds at least (`reachbench.execution.checkpoint`; None: none).
    A run that another live process of this host is running is left to it (`left_running`).
    """
    out = out or sys.stdout
    report = SuiteReport()
    to_run = _choose_runs(suites, store, retry_failed, out, report)
    name = "+".join(suite.name for suite in suites)
    if not to_run:
        others = f" ({len(report.left_running)} left to another process of this host)" if report.left_running else ""
        print(f"{name}: nothing to run{others}", file=out)
        return report
    tasks = [
        RunTask(r.run_id, r.title, r.config.model_dump_json(), checkpoint_every) for r in to_run.values() if r.broken is None
    ]
    report.started = list(to_run)
    report.progress = _suite_progress(to_run, store, executor)
    bar = _RunBar(name, to_run, store, report, out, progress)
    started = time.perf_counter()
    for run in to_run.values():
        if run.broken is not None:
            bar.on_outcome(RunOutcome(run.run_id, run.title, False, 0.0, error=run.broken))
    limit = None
    if time_limit is not None:
        prices = _FreshEstimates(store, to_run)
        limit = TimeLimit(time_limit, prices, prices.guess)
    try:
        # Without a bar nobody reads the reports: the workers then send none.
        admit = bar.admission(limit) if limit is not None else None
        executor.run(tasks, store.root, bar.on_outcome, bar.on_steps if progress else None, admit)
    finally:
        bar.close()
    _print_summary(name, report, limit, time_limit, time.perf_counter() - started, out)
    return report


def _choose_runs(
    suites: list[Suite], store: ResultStore, retry_failed: bool, out: TextIO, report: SuiteReport
) -> dict[str, SuiteRun]:
    """The runs to start, each run id once, with a line per suite; corrupt logs are set aside."""
    to_run: dict[str, SuiteRun] = {}
    for suite in suites:
        plan = plan_suite(suite, store)
        failed_before = plan.runs_with("failed")
        # --retry-failed leaves only failed runs to another process: it would start no other.
        running = [r for r in plan.runs_with("running") if not retry_failed or store.failure(r.run_id).exists()]
        corrupt = [] if retry_failed else plan.runs_with("corrupt")  # --retry-failed reruns failed runs only
        for run in corrupt:
            print(
                f"{suite.name}: {store.log(run.run_id)} is not a whole MCAP file; moved to "
                f"{store.set_aside(run.run_id)} and redoing the run",
                file=out,
            )
        chosen = failed_before if retry_failed else plan.runs_with("missing") + corrupt
        if not retry_failed:
            report.skipped_failed += [r for r in failed_before if r.run_id not in {x.run_id for x in report.skipped_failed}]
        print(
            f"{suite.name}: {len(suite.runs)} runs; {len(plan.runs_with('done'))} already done, "
            + (f"{len(running)} running in another process, " if running else "")
            + f"{len(failed_before)} failed before, {len(chosen)} to run"
            + (f" (profile {suite.profile})" if suite.profile else ""),
            file=out,
        )
        for run in running:
            if run.run_id not in report.left_running:
                report.left_running.append(run.run_id)
                owners = ", ".join(f"pid {f.pid}@{f.host}" for f in store.in_flight(run.run_id))
                print(
                    f"{suite.name}: left to {owners or 'its process'}: {run.run_id}  {run.title} seed={run.config.seed}", file=out
                )
        for run in chosen:
            to_run.setdefault(run.run_id, run)
    return to_run


class _RunBar:
    """The suite's progress bar and its line per ended run; it records each outcome in the
    report and the store (a failure record, or the clearing of an old one)."""

    def __init__(
        self, name: str, to_run: dict[str, SuiteRun], store: ResultStore, report: SuiteReport, out: TextIO, progress: bool
    ) -> None:
        assert report.progress is not None
        self.to_run, self.store, self.report, self.out = to_run, store, report, out
        self.accounting = report.progress
        self.labels = {run.run_id: f"{run.title} [{run.config.env.label()} seed={run.config.seed}]" for run in to_run.values()}
        # Into a log file (nohup, CI) a redraw every 0.1 s would fill it: redraw every 30 s there.
        interactive = getattr(out, "isatty", lambda: False)()
        self.bar = tqdm(
            total=self.accounting.total,
            desc=name,
            unit="step",
            file=out,
            dynamic_ncols=True,
            disable=not progress,
            mininterval=0.1 if interactive else 30.0,
        )
        self.bar.set_postfix_str(self.accounting.postfix(), refresh=False)

    def advance(self, steps: int) -> None:
        self.bar.set_postfix_str(self.accounting.postfix(), refresh=False)  # drawn by the update
        self.bar.update(steps)

    def on_steps(self, run_id: str, real_steps: int) -> None:
        self.advance(self.accounting.report(run_id, real_steps))

    def on_outcome(self, outcome: RunOutcome) -> None:
        remainder = self.accounting.end(outcome.run_id, outcome.ok)  # first: the bar redrawn by the line shows it
        if outcome.ok:
            self.store.clear_failure(outcome.run_id)
            self.report.finished.append(outcome.run_id)
            self.bar.write(f"done    {outcome.run_id}  {self.labels[outcome.run_id]}  ({outcome.seconds:.0f}s)", file=self.out)
        else:
            run = self.to_run[outcome.run_id]
            path = self.store.record_failure(outcome.run_id, outcome.label, run.config.model_dump_json(), outcome.error or "")
            self.report.failed.append(outcome)
            last_line = (outcome.error or "").strip().splitlines()[-1:] or ["?"]
            self.bar.write(
                f"FAILED  {outcome.run_id}  {self.labels[outcome.run_id]}: {last_line[0]}  (traceback: {path})", file=self.out
            )
        self.advance(remainder)

    def admission(self, limit: TimeLimit) -> Callable[[RunTask], bool]:
        """The executor's check before each start: a run the time limit holds back is deferred
        and its steps leave the bar's total."""

        def admit(task: RunTask) -> bool:
            if limit.admits(task.run_id):
                return True
            self.report.deferred.append(task.run_id)
            self.bar.total -= self.accounting.defer(task.run_id)
            self.bar.set_postfix_str(self.accounting.postfix(), refresh=False)
            self.bar.refresh()
            return False

        return admit

    def close(self) -> None:
        self.bar.close()


def _print_summary(
    name: str, report: SuiteReport, limit: TimeLimit | None, time_limit: float | None, seconds: float, out: TextIO
) -> None:
    """What ended, and what the time limit held back or could not price."""
    print(f"{name}: {len(report.finished)} finished, {len(report.failed)} failed in {seconds:.0f}s", file=out)
    if report.left_running:
        print(
            f"{name}: {len(report.left_running)} run(s) left to the other process of this host that runs them; "
            "a `run` after it ends finds them done (or resumes them from their snapshots)",
            file=out,
        )
    if report.deferred:
        report.started = [run_id for run_id in report.started if run_id not in set(report.deferred)]
        print(
            f"{name}: {len(report.deferred)} run(s) not started: the cost model expects them to end after the "
            f"time limit ({clock_text(time_limit or 0)}); the next `run` starts them",
            file=out,
        )
    if limit is not None and limit.unpriced:
        print(
            f"{name}: {len(limit.unpriced)} run(s) started without an estimate (no finished log or probe prices their "
            "run family), so the time limit could not hold them back; `run --dry-run --probe` prices them",
            file=out,
        )
    if limit is not None and limit.guessed:
        print(
            f"{name}: {len(limit.guessed)} run(s) of an algorithm no log or probe prices were started on a guess "
            "(the slowest rate known); `run --dry-run --probe` prices them",
            file=out,
        )


class _FreshEstimates:
    """A run's estimated wall time by run id, from a cost model re-read whenever the number of
    finished logs has changed (a run that just ended calibrates the next start); a run with a
    snapshot of this code is priced at the part after it."""

    def __init__(self, store: ResultStore, to_run: dict[str, SuiteRun]) -> None:
        self.store, self.to_run = store, to_run
        self._finished = -1
        self._model = CostModel()
        self._code = code_version()

    def _fresh_model(self) -> CostModel:
        finished = sum(1 for _ in self.store.root.glob(f"*{FINISHED_SUFFIX}"))
        if finished != self._finished:
            self._finished, self._model = finished, CostModel.from_results(self.store.root)
        return self._model

    def __call__(self, run_id: str) -> float | None:
        return self._left(run_id, self._fresh_model().run_seconds(self.to_run[run_id].config))

    def guess(self, run_id: str) -> float | None:
        return self._left(run_id, self._fresh_model().slowest_rate_seconds(self.to_run[run_id].config))

    def _left(self, run_id: str, whole: float | None) -> float | None:
        """The part of a run's price after its snapshot, where the run resumes from it."""
        done = self.store.snapshot_done(run_id, self._code)
        return None if whole is None else whole * (1.0 - (done or 0.0))


def _suite_progress(to_run: dict[str, SuiteRun], store: ResultStore, executor: Executor) -> SuiteProgress:
    """The accounting of the bar: each run's upper bound on real steps and its cost-model rate
    (calibrated on the finished logs, as `run`'s estimate before the start); the estimate
    needs the number of workers, which only the local executor has."""
    model = CostModel.from_results(store.root)
    max_steps, rates = {}, {}
    for run_id, run in to_run.items():
        max_steps[run_id] = steps = run.config.budget.max_steps(run.config.env.horizon)
        seconds = model.run_seconds(run.config)
        rates[run_id] = seconds / steps if seconds is not None and steps > 0 else None
    return SuiteProgress(max_steps, rates, getattr(executor, "jobs", None))
