"""Progress of a suite in real steps: the accounting behind its bar, and the workers' side.

Workers report a run's real steps so far (cumulative, not increments): a lost or late
report then never skews the count, and a run that reruns after a worker died is not
counted twice. When a run ends, ok or failed, whatever its reports left short of its
budget's upper bound is credited at once, so the bar always ends at its total.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from reachbench.execution.estimate import pack_onto_workers


@dataclass
class _RunProgress:
    max_steps: int
    seconds_per_step: float | None
    credited: int = 0
    reports: int = 0
    ended: bool = False


class SuiteProgress:
    """Real steps done across the runs of a suite, out of the sum of their budgets' upper bounds.

    :param max_steps: each run's upper bound on real steps (``budget.max_steps(horizon)``), by run id
    :param seconds_per_step: each run's cost-model rate, by run id; a run missing here or with
        None has no calibration and is left out of the cost-model estimate
    :param workers: parallel workers the runs are packed onto for the estimate; None: no estimate
    """

    def __init__(
        self,
        max_steps: dict[str, int],
        seconds_per_step: dict[str, float | None] | None = None,
        workers: int | None = None,
    ) -> None:
        rates = seconds_per_step or {}
        self._runs = {run_id: _RunProgress(steps, rates.get(run_id)) for run_id, steps in max_steps.items()}
        self.workers = workers
        self.total = sum(max_steps.values())
        self.done = 0
        self.reports = 0
        self.finished = 0
        self.failed = 0
        self.deferred = 0

    def report(self, run_id: str, real_steps: int) -> int:
        """Take a worker's report of a run's real steps so far; return the steps newly credited
        (0 for a run already ended or one that has not caught up with an earlier attempt)."""
        run = self._runs[run_id]
        self.reports += 1
        run.reports += 1
        if run.ended:
            return 0
        return self._credit(run, min(real_steps, run.max_steps) - run.credited)

    def end(self, run_id: str, ok: bool) -> int:
        """Mark a run ended; return the remainder of its upper bound credited now (an
        episode budget, a failure or a missing last report leave one)."""
        run = self._runs[run_id]
        if run.ended:
            return 0
        run.ended = True
        self.finished += ok
        self.failed += not ok
        return self._credit(run, run.max_steps - run.credited)

    def defer(self, run_id: str) -> int:
        """Take a run that will not start this time out of the total; return the steps taken out."""
        run = self._runs[run_id]
        if run.ended:
            return 0
        run.ended = True
        self.deferred += 1
        removed = run.max_steps - run.credited
        self.total -= removed
        return removed

    def reports_of(self, run_id: str) -> int:
        """How many step reports arrived for a run (those after its end included)."""
        return self._runs[run_id].reports

    def _credit(self, run: _RunProgress, steps: int) -> int:
        steps = max(steps, 0)
        run.credited += steps
        self.done += steps
        return steps

    def model_seconds_left(self) -> tuple[float, bool] | None:
        """The cost model's wall time of the steps still to do, packed onto the workers, and
        whether it covers every open run; None without workers or any calibrated open run."""
        open_runs = [run for run in self._runs.values() if not run.ended]
        costs = [run.seconds_per_step * (run.max_steps - run.credited) for run in open_runs if run.seconds_per_step is not None]
        if self.workers is None or not costs:
            return None
        return pack_onto_workers(costs, self.workers), len(costs) == len(open_runs)

    def postfix(self) -> str:
        """`runs=ended/all done=N failed=N` (`later=N`: runs a time limit holds back for a
        later call) and, where the cost model knows, `est=H:MM:SS`
        (with a `+` where some open runs have no calibration and are not counted)."""
        text = f"runs={self.finished + self.failed}/{len(self._runs) - self.deferred} done={self.finished} failed={self.failed}"
        if self.deferred:
            text += f" later={self.deferred}"
        left = self.model_seconds_left()
        if left is not None:
            seconds, complete = left
            text += f" est={clock_text(seconds)}" + ("" if complete else "+")
        return text


def clock_text(seconds: float) -> str:
    """`H:MM:SS`."""
    hours, rest = divmod(int(round(seconds)), 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}"


class StepReporter:
    """The worker's side: called with a run's real steps after every step, it sends
    ``(run_id, real_steps)`` on `queue` at the first step, then at most every `interval`
    seconds, and on `flush` (at the end of the run).

    Reporting costs a clock read per step and a put per interval, nothing a training step
    notices. It never fails a run: once the queue is gone (the driver stopped), it goes quiet.

    :param queue: anything with ``put`` (a ``multiprocessing.Manager().Queue()`` across processes)
    :param run_id: the run being reported
    :param interval: seconds between reports
    """

    def __init__(self, queue: Any, run_id: str, interval: float = 0.5) -> None:
        self.queue = queue
        self.run_id = run_id
        self.interval = interval
        self._steps = 0
        self._sent = 0
        self._last = -float("inf")  # the first step reports at once: the bar moves from the start

    def __call__(self, real_steps: int) -> None:
        self._steps = real_steps
        now = time.monotonic()
        if now - self._last >= self.interval:
            self._last = now
            self.flush()

    def flush(self) -> None:
        if self.queue is None or self._steps == self._sent:
            return
        try:
            self.queue.put((self.run_id, self._steps))
        except (OSError, EOFError):  # the manager process is gone: progress is cosmetic, the run is not
            self.queue = None
            return
        self._sent = self._steps


def drain(reports: Any, on_steps: Callable[[str, int], None]) -> bool:
    """Hand every report waiting on `reports` (a queue) to `on_steps`, without blocking;
    False once the queue is gone (its manager process died), so the caller stops asking."""
    while True:
        try:
            run_id, steps = reports.get_nowait()
        except queue.Empty:
            return True
        except (OSError, EOFError):
            return False
        on_steps(run_id, steps)
