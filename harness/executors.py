"""Where runs execute. A suite never knows: it hands tasks to an `Executor`.

The local executor is a process pool with one torch thread per worker. A worker that
dies (OOM, SIGKILL) fails only the runs it held; the pool is rebuilt for the rest.
"""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Protocol

from harness.runlog.writer import remove_stale_partials


@dataclass(frozen=True)
class RunTask:
    run_id: str
    label: str
    config_json: str


@dataclass(frozen=True)
class RunOutcome:
    run_id: str
    label: str
    ok: bool
    seconds: float
    log: str | None = None
    error: str | None = None


def execute_task(task: RunTask, results_dir: str) -> RunOutcome:
    """Run one task in this process; never raises for a failing run (only on interrupt)."""
    from harness.config import RunConfig
    from harness.run import execute_run

    started = time.perf_counter()
    try:
        config = RunConfig.model_validate_json(task.config_json)
        path = execute_run(config, Path(results_dir))
    except Exception:
        return RunOutcome(task.run_id, task.label, False, time.perf_counter() - started, error=traceback.format_exc())
    return RunOutcome(task.run_id, task.label, True, time.perf_counter() - started, log=str(path))


class Executor(Protocol):
    """Runs tasks and reports each outcome as soon as it is known."""

    def run(self, tasks: Iterable[RunTask], results_dir: Path, on_outcome: Callable[[RunOutcome], None]) -> None: ...


def _init_worker() -> None:
    import torch

    torch.set_num_threads(1)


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
        for task in in_flight:
            remove_stale_partials(Path(results_dir), task.run_id)

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = jobs or os.cpu_count() or 1

    def _pool(self) -> ProcessPoolExecutor:
        # spawn: no inherited torch/MuJoCo state; workers are reused across runs.
        return ProcessPoolExecutor(
            max_workers=self.jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker
        )

    def run(self, tasks: Iterable[RunTask], results_dir: Path, on_outcome: Callable[[RunOutcome], None]) -> None:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        queue = list(tasks)
        while queue:
            pool = self._pool()
            pending: dict[Future[RunOutcome], RunTask] = {}
            try:
                while queue or pending:
                    while queue and len(pending) < self.jobs:
                        task = queue.pop(0)
                        pending[pool.submit(execute_task, task, str(results_dir))] = task
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        task = pending.pop(future)
                        try:
                            on_outcome(future.result())
                        except BrokenProcessPool:
                            on_outcome(RunOutcome(task.run_id, task.label, False, 0.0, error="worker process died (killed or out of memory)"))
            except BrokenProcessPool:
                # The pool is unusable; runs still in flight died with it.
                for task in pending.values():
                    on_outcome(RunOutcome(task.run_id, task.label, False, 0.0, error="worker process died (killed or out of memory)"))
            except BaseException:  # Ctrl-C: the workers got SIGINT too and abort their runs
                self._stop(pool, results_dir, pending.values())
                raise
            else:
                pool.shutdown(wait=True)
                return
            pool.shutdown(wait=False, cancel_futures=True)
