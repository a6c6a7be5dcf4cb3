"""Running suites on a Ray cluster, behind the same `Executor` interface as the local pool.

Each run is one Ray task with one CPU (and `gpus_per_run` GPUs where asked). The task
runs into a scratch directory on its node and returns the finished MCAP file's bytes; the
driver publishes them into the results directory with the same never-replace rename as a
local run. So results land in the same place whether or not the cluster shares a
filesystem with the driver, and a node that dies mid-run never leaves a partial file in
the results. A task whose worker process dies is retried by Ray (`max_retries`); a run
that raises is a failed run, not retried.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable

from harness.errors import ReachbenchError
from harness.executors import AdmitHook, RunOutcome, RunTask, StepsHook, execute_task
from harness.runlog.writer import log_path, partial_path_for, publish, write_durably

INSTALL_HINT = "pip install 'reachbench[ray]' (or `.venv/bin/pip install ray`)"


def run_on_node(task: RunTask) -> tuple[RunOutcome, bytes | None]:
    """The Ray task: one run in a scratch directory; returns its outcome and log bytes."""
    with tempfile.TemporaryDirectory(prefix="reachbench-ray-") as scratch:
        outcome = execute_task(task, scratch)
        data = Path(outcome.log).read_bytes() if outcome.ok and outcome.log else None
    return outcome, data


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ReachbenchError(f"--executor ray needs Ray, which is not installed: {INSTALL_HINT}") from None
    return ray


class RayExecutor:
    """Runs tasks on the Ray cluster at `address` (`auto`, `HOST:PORT` or `ray://HOST:PORT`),
    or on a fresh local Ray instance when `address` is None."""

    def __init__(self, address: str | None = None, gpus_per_run: float = 0.0, max_retries: int = 2) -> None:
        self.ray = _import_ray()
        self.address = address
        self.gpus_per_run = gpus_per_run
        self.max_retries = max_retries

    def _connect(self) -> None:
        try:
            self.ray.init(address=self.address, ignore_reinit_error=True, log_to_driver=False,
                          include_dashboard=False, logging_level="ERROR")
        except (ConnectionError, RuntimeError, ValueError) as error:
            raise ReachbenchError(f"--address {self.address}: cannot connect to a Ray cluster ({error})") from None

    def run(
        self, tasks: Iterable[RunTask], results_dir: Path, on_outcome: Callable[[RunOutcome], None],
        on_steps: StepsHook | None = None, admit: AdmitHook | None = None,
    ) -> None:
        """`on_steps` is not called: runs on remote nodes do not report their steps as they
        go, so a suite's progress bar advances by a run's steps when it ends. Every task is
        handed to the cluster at once, so there is no turn at which to ask `admit`."""
        if admit is not None:
            raise ReachbenchError("the Ray executor hands every run to the cluster at once: it cannot hold runs back (--time-limit)")
        ray = self.ray
        self._connect()
        remote = ray.remote(
            num_cpus=1, num_gpus=self.gpus_per_run, max_retries=self.max_retries, retry_exceptions=False
        )(run_on_node)
        pending = {remote.remote(task): task for task in tasks}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    on_outcome(self._collect(ref, pending.pop(ref), Path(results_dir)))
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        finally:
            ray.shutdown()

    def _collect(self, ref: Any, task: RunTask, results_dir: Path) -> RunOutcome:
        try:
            outcome, data = self.ray.get(ref)
        except self.ray.exceptions.RayError as error:
            # Retries exhausted (the worker or node kept dying), or the task was cancelled.
            return RunOutcome(task.run_id, task.label, False, 0.0, error=f"Ray task failed: {type(error).__name__}: {error}")
        if not outcome.ok or data is None:
            return outcome
        results_dir.mkdir(parents=True, exist_ok=True)
        final = log_path(results_dir, task.run_id)
        partial = partial_path_for(final)
        write_durably(partial, data)
        publish(partial, final)
        return RunOutcome(outcome.run_id, outcome.label, True, outcome.seconds, log=str(final))
