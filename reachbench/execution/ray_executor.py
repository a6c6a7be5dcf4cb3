"""Running suites on a Ray cluster, behind the same `Executor` interface as the local pool.

Each run is one Ray task with one CPU (and `gpus_per_run` GPUs where asked). The task
runs into a scratch directory on its node and returns the finished MCAP file's bytes; the
driver publishes them into the results directory with the same never-replace rename as a
local run. So results land in the same place whether or not the cluster shares a
filesystem with the driver, and a node that dies mid-run never leaves a partial file in
the results. A task whose worker process dies is retried by Ray (`max_retries`); a run
that raises is a failed run, not retried.

Snapshots travel the same way, through a small relay actor: a task hands each snapshot
it writes to the relay, the driver copies the relay's new ones into its results
directory, and a task (a retry on another node, or a run the driver had a snapshot of)
starts from the relay's latest snapshot of its run. So a retried run resumes where the
last attempt's snapshot was taken, and a later `run` resumes from the driver's copy.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from reachbench.core.errors import ReachbenchError
from reachbench.execution.executors import AdmitHook, RunOutcome, RunTask, StepsHook, execute_task
from reachbench.runlog.files import log_path, partial_path_for, publish, write_durably
from reachbench.store.snapshot import remove_snapshot, snapshot_path, write_snapshot_bytes

INSTALL_HINT = "pip install 'reachbench[ray]' (or `.venv/bin/pip install ray`)"
#: Seconds between the driver's copies of new snapshots from the relay.
_POLL_SECONDS = 1.0


class SnapshotRelay:
    """The latest snapshot file of each run in flight, held for the driver and for retries
    (a Ray actor)."""

    def __init__(self) -> None:
        self._latest: dict[str, bytes] = {}
        self._new: set[str] = set()

    def put(self, run_id: str, data: bytes) -> None:
        self._latest[run_id] = data
        self._new.add(run_id)

    def get(self, run_id: str) -> bytes | None:
        return self._latest.get(run_id)

    def take_new(self) -> dict[str, bytes]:
        new, self._new = {run_id: self._latest[run_id] for run_id in self._new}, set()
        return new

    def drop(self, run_id: str) -> None:
        self._latest.pop(run_id, None)
        self._new.discard(run_id)


def run_on_node(task: RunTask, relay: Any = None) -> tuple[RunOutcome, bytes | None]:
    """The Ray task: one run in a scratch directory, from the relay's snapshot of it if it
    has one, shipping each new snapshot to the relay; returns its outcome and log bytes."""
    import ray

    with tempfile.TemporaryDirectory(prefix="reachbench-ray-") as scratch:
        on_snapshot = None
        if relay is not None:
            data = ray.get(relay.get.remote(task.run_id))
            if data is not None:
                write_snapshot_bytes(snapshot_path(Path(scratch), task.run_id), data)

            def on_snapshot(path: Path, _: int) -> None:
                # Waited for: once the run goes on, its snapshot is off this node.
                ray.get(relay.put.remote(task.run_id, path.read_bytes()))

        outcome = execute_task(task, scratch, on_snapshot=on_snapshot)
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
            self.ray.init(
                address=self.address,
                ignore_reinit_error=True,
                log_to_driver=False,
                include_dashboard=False,
                logging_level="ERROR",
            )
        except (ConnectionError, RuntimeError, ValueError) as error:
            raise ReachbenchError(f"--address {self.address}: cannot connect to a Ray cluster ({error})") from None

    def run(
        self,
        tasks: Iterable[RunTask],
        results_dir: Path,
        on_outcome: Callable[[RunOutcome], None],
        on_steps: StepsHook | None = None,
        admit: AdmitHook | None = None,
    ) -> None:
        """`on_steps` is not called: runs on remote nodes do not report their steps as they
        go, so a suite's progress bar advances by a run's steps when it ends. Every task is
        handed to the cluster at once, so there is no turn at which to ask `admit`."""
        if admit is not None:
            raise ReachbenchError(
                "the Ray executor hands every run to the cluster at once: it cannot hold runs back (--time-limit)"
            )
        ray = self.ray
        self._connect()
        results_dir = Path(results_dir)
        remote = ray.remote(num_cpus=1, num_gpus=self.gpus_per_run, max_retries=self.max_retries, retry_exceptions=False)(
            run_on_node
        )
        tasks = list(tasks)
        relay = ray.remote(num_cpus=0)(SnapshotRelay).remote()
        for task in tasks:
            if (path := snapshot_path(results_dir, task.run_id)).exists():
                ray.get(relay.put.remote(task.run_id, path.read_bytes()))
        ray.get(relay.take_new.remote())  # those are the driver's own already
        pending = {remote.remote(task, relay): task for task in tasks}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1, timeout=_POLL_SECONDS)
                self._keep_snapshots(relay, results_dir, pending.values())
                for ref in done:
                    task = pending.pop(ref)
                    outcome = self._collect(ref, task, results_dir)
                    if outcome.ok:
                        relay.drop.remote(task.run_id)
                        remove_snapshot(results_dir, task.run_id)
                    on_outcome(outcome)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        finally:
            ray.shutdown()

    def _keep_snapshots(self, relay: Any, results_dir: Path, in_flight: Iterable[RunTask]) -> None:
        """Copy the relay's new snapshots of runs still in flight into the results directory."""
        running = {task.run_id for task in in_flight}
        new = self.ray.get(relay.take_new.remote())
        if new:
            results_dir.mkdir(parents=True, exist_ok=True)
        for run_id, data in new.items():
            if run_id in running:
                write_snapshot_bytes(snapshot_path(results_dir, run_id), data)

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
