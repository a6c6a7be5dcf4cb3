"""Where runs execute. A suite never knows: it hands tasks to an `Executor`.

The local executor is a process pool with one torch thread per worker. A worker that
dies (OOM, SIGKILL, a segfault) takes the pool down; the pool is rebuilt, the runs that
were in flight beside it rerun one at a time, and only the run that kills a worker while
running alone is reported failed.

Where the caller wants them, the workers report each run's real steps as it goes, through a
queue in a manager process that outlives the pool rebuilds (`reachbench.execution.progress`).
"""

from __future__ import annotations

import ctypes
import gc
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Protocol

from reachbench.execution.checkpoint import DEFAULT_CHECKPOINT_EVERY, SnapshotHook
from reachbench.execution.progress import StepReporter, drain
from reachbench.runlog.files import remove_stale_partials


@dataclass(frozen=True)
class RunTask:
    run_id: str
    label: str
    config_json: str
    #: Seconds between the run's snapshots at least (see `reachbench.execution.checkpoint`); None: none.
    checkpoint_every: float | None = DEFAULT_CHECKPOINT_EVERY


@dataclass(frozen=True)
class RunOutcome:
    run_id: str
    label: str
    ok: bool
    seconds: float
    log: str | None = None
    error: str | None = None


StepsHook = Callable[[str, int], None]
"""Called with a run id and its real steps so far, while the run is in flight."""

AdmitHook = Callable[[RunTask], bool]
"""Called just before a task would start: False passes it over for good (it is not run and
gets no outcome); the caller keeps account of what it passed over."""


def execute_task(task: RunTask, results_dir: str, reports: Any = None, on_snapshot: SnapshotHook | None = None) -> RunOutcome:
    """Run one task in this process, resuming from its snapshot in `results_dir` if it has
    one; never raises for a failing run (only on interrupt).

    :param reports: a queue on which the run's real steps so far are put as it goes
        (see `reachbench.execution.progress.StepReporter`); None: no reports
    :param on_snapshot: called after each snapshot the run writes
    """
    from reachbench.core.config import RunConfig
    from reachbench.execution.single_run import execute_run

    started = time.perf_counter()
    reporter = StepReporter(reports, task.run_id) if reports is not None else None
    try:
        config = RunConfig.model_validate_json(task.config_json)
        path = execute_run(
            config,
            Path(results_dir),
            on_steps=reporter,
            checkpoint_every=task.checkpoint_every,
            on_snapshot=on_snapshot,
        )
    except (Exception, SystemExit):  # a plugin calling sys.exit() fails its own run, not the suite
        return RunOutcome(task.run_id, task.label, False, time.perf_counter() - started, error=traceback.format_exc())
    finally:
        if reporter is not None:
            reporter.flush()  # before the outcome: the driver reads the last report first
        release_freed_memory()
    return RunOutcome(task.run_id, task.label, True, time.perf_counter() - started, log=str(path))


def release_freed_memory() -> None:
    """Give the memory a finished run freed back to the OS (glibc keeps it otherwise).

    A pool worker runs many runs; without this its resident size ratchets up run after run
    (fragmented arenas), so `--jobs N` would need far more memory than one run does.
    """
    gc.collect()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6").malloc_trim(0)
        except (OSError, AttributeError):  # not glibc (musl): nothing to trim
            pass


class Executor(Protocol):
    """Runs tasks and reports each outcome as soon as it is known; where it can, it also
    calls `on_steps` with runs' real steps so far while they are in flight. With `admit`,
    a task starts only if `admit` says so when its turn comes (an executor that hands out
    all tasks at once cannot ask and refuses it)."""

    def run(
        self,
        tasks: Iterable[RunTask],
        results_dir: Path,
        on_outcome: Callable[[RunOutcome], None],
        on_steps: StepsHook | None = None,
        admit: AdmitHook | None = None,
    ) -> None: ...


def _init_worker() -> None:
    import threading

    import torch
    from tqdm import tqdm

    torch.set_num_threads(1)
    # tqdm's default lock is a multiprocessing semaphore; one a killed worker held would be
    # reported as leaked at exit. A worker's bars are its own, so a thread lock is enough.
    tqdm.set_lock(threading.RLock())


class _WorkerDied(Exception):
    """A worker process ended abruptly; the pool and every run in it are gone."""

    def __init__(self, tasks: list[RunTask]) -> None:
        super().__init__(f"{len(tasks)} runs in flight")
        self.tasks = tasks


def _death_message(workers: list[multiprocessing.process.BaseProcess]) -> str:
    """Why the worker died, from its exit code. The pool terminates the survivors with
    SIGTERM, so another cause is the dead worker's own; SIGTERM only when all show it."""
    codes = [w.exitcode for w in workers if w.exitcode not in (None, 0)]
    codes = [c for c in codes if c != -signal.SIGTERM] or codes
    if codes and codes[0] < 0:
        cause = f"killed by {signal.Signals(-codes[0]).name}"
    elif codes:
        cause = f"exit code {codes[0]}"
    else:
        cause = "no exit code"
    return f"worker process died ({cause}): killed, out of memory or crashed in native code"


class LocalProcessExecutor:
    """A pool of `jobs` worker processes on this machine."""

    @staticmethod
    def _stop(pool: ProcessPoolExecutor, results_dir: Path, in_flight: Iterable[RunTask]) -> None:
        """Wait for the workers to exit (terminating any that linger), then remove what the
        interrupted runs left, so that stopping never leaves a partial log behind."""
        workers = list((pool._processes or {}).values())  # the pool keeps no public handle
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            worker.join(timeout=10)
            if worker.is_alive():
                worker.terminate()
                worker.join(timeout=5)
        pool.shutdown(wait=True)  # joins the pool's own threads and releases its queues
        for task in in_flight:
            remove_stale_partials(Path(results_dir), task.run_id)

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = jobs or os.cpu_count() or 1

    def _pool(self) -> ProcessPoolExecutor:
        # spawn: no inherited torch/MuJoCo state; workers are reused across runs.
        return ProcessPoolExecutor(
            max_workers=self.jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker
        )

    def run(
        self,
        tasks: Iterable[RunTask],
        results_dir: Path,
        on_outcome: Callable[[RunOutcome], None],
        on_steps: StepsHook | None = None,
        admit: AdmitHook | None = None,
    ) -> None:
        if on_steps is None:
            self._run(list(tasks), results_dir, on_outcome, None, None, admit)
            return
        # The reports travel through a manager process, not a multiprocessing.Queue: a worker
        # killed mid-put cannot leave a lock held that would block every other worker. The
        # manager ignores SIGINT, so Ctrl-C stops the runs, not their reporting; it lives
        # across the pool rebuilds after a worker died.
        manager = SyncManager(ctx=multiprocessing.get_context("spawn"))
        manager.start(signal.signal, (signal.SIGINT, signal.SIG_IGN))
        try:
            self._run(list(tasks), results_dir, on_outcome, manager.Queue(), on_steps, admit)
        finally:
            manager.shutdown()

    def _run(
        self,
        queue: list[RunTask],
        results_dir: Path,
        on_outcome: Callable[[RunOutcome], None],
        reports: Any,
        on_steps: StepsHook | None,
        admit: AdmitHook | None = None,
    ) -> None:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        # Runs that were in flight beside others when a worker died: which one killed it is
        # unknown, so each reruns alone; a run that kills its worker alone has failed.
        suspects: list[RunTask] = []
        # Reports are drained between waits: before each outcome, so a run's last report
        # precedes its end, and every `poll` seconds while runs are in flight.
        poll = 0.25 if reports is not None else None
        while queue or suspects:
            pool = self._pool()
            pending: dict[Future[RunOutcome], RunTask] = {}
            workers: list[multiprocessing.process.BaseProcess] = []

            # Called only within this iteration of the loop, so it sees this iteration's pool.
            def submit(task: RunTask, put_back: list[RunTask]) -> None:
                if admit is not None and not admit(task):
                    return
                try:
                    pending[pool.submit(execute_task, task, str(results_dir), reports)] = task  # noqa: B023
                except BrokenProcessPool:  # a worker died since the last wait
                    put_back.insert(0, task)
                    raise _WorkerDied(list(pending.values())) from None  # noqa: B023

            try:
                while queue or suspects or pending:
                    if suspects and not pending:
                        submit(suspects.pop(0), suspects)  # alone: nothing else is in flight
                    elif not suspects:
                        while queue and len(pending) < self.jobs:
                            submit(queue.pop(0), queue)
                    workers = list((pool._processes or {}).values())  # the pool keeps no public handle
                    done, _ = wait(pending, timeout=poll, return_when=FIRST_COMPLETED)
                    if reports is not None and on_steps is not None and not drain(reports, on_steps):
                        reports = None  # the manager died; runs end without step reports
                    died: list[RunTask] = []
                    for future in done:
                        task = pending.pop(future)
                        if isinstance(future.exception(), BrokenProcessPool):
                            died.append(task)
                        else:
                            on_outcome(future.result())
                    if died:
                        raise _WorkerDied([*died, *pending.values()])
            except _WorkerDied as death:
                # After the stop, which joins the pool's manager thread: that thread reaps the
                # workers concurrently, and an exit code read before it is done may be missing.
                self._stop(pool, results_dir, death.tasks)
                message = _death_message(workers)
                if len(death.tasks) == 1:
                    on_outcome(RunOutcome(death.tasks[0].run_id, death.tasks[0].label, False, 0.0, error=message))
                else:
                    suspects.extend(death.tasks)
            except BaseException:  # Ctrl-C: the workers got SIGINT too and abort their runs
                self._stop(pool, results_dir, pending.values())
                raise
            else:
                pool.shutdown(wait=True)
