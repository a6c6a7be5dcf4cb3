"""When a run writes its snapshot, and the process-wide state a snapshot holds beside the
algorithm's and the envs' (Python's, numpy's and torch's global generators).

A snapshot is due at the first evaluation mark once `period` seconds have passed since the
last one (or since the start); a run without evaluation marks is due once the period has
passed. It is written at the algorithm's next `safe_point` (the start of an episode for
the built-in loops), where the algorithm's state is whole.
"""

from __future__ import annotations

import random
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from reachbench.core.errors import ReachbenchError
from reachbench.execution.time_limit import parse_duration
from reachbench.store.snapshot import write_snapshot

#: `--checkpoint-every`'s default: at most one snapshot per 5 minutes of a run.
DEFAULT_CHECKPOINT_EVERY = 300.0

SnapshotHook = Callable[[Path, int], None]
"""Called with the snapshot's path and how many this attempt of the run has written, after each write."""


def parse_checkpoint_every(text: str) -> float | None:
    """`--checkpoint-every`: seconds (`300`, `0.5`) or a duration (`5m`, `1h`); `0`: no snapshots (None)."""
    if text.strip() in ("0", "0.0", "0s", "0m"):
        return None
    return parse_duration(text, "--checkpoint-every")


def global_rng_state() -> dict[str, Any]:
    # numpy and torch here, not at import: the driver needs only the period's default and parser.
    import numpy as np
    import torch

    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_initialized() else None,
    }


def set_global_rng_state(state: dict[str, Any]) -> None:
    import numpy as np
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if state["cuda"] is not None:
        torch.cuda.set_rng_state_all(state["cuda"])


class Checkpointer:
    """Decides when a snapshot is due and writes it at the next safe point.

    :param path: the run's snapshot file
    :param header: what identifies the run and code (`reachbench.store.snapshot.identity`)
    :param period: seconds between snapshots at least; None: never
    :param capture: the whole state to save, or None where it cannot be taken (said once)
    :param progress: how far the run is, for the header (`status` reads it)
    :param on_snapshot: called after each write
    :param marks: whether the run has evaluation marks between its start and end
    """

    def __init__(
        self,
        path: Path,
        header: dict[str, Any],
        period: float | None,
        capture: Callable[[], dict[str, Any] | None],
        progress: Callable[[], dict[str, Any]],
        on_snapshot: SnapshotHook | None = None,
        marks: bool = True,
    ) -> None:
        self.path = path
        self.header = header
        self.period = period
        self._capture = capture
        self._progress = progress
        self._on_snapshot = on_snapshot
        self._marks = marks
        self._last = time.monotonic()
        self._mark_passed = False
        self.written = 0
        self.seconds_writing = 0.0
        self.last_size = 0

    def evaluation_mark(self) -> None:
        # Only a mark after the period counts: one just before it does not make the next
        # safe point (maybe minutes later, past the period) due.
        self._mark_passed = self._mark_passed or self._period_passed()

    def _period_passed(self) -> bool:
        return self.period is not None and time.monotonic() - self._last >= self.period

    @property
    def due(self) -> bool:
        return self._period_passed() and (self._mark_passed or not self._marks)

    def safe_point(self) -> None:
        if not self.due:
            return
        started = time.perf_counter()
        try:
            state = self._capture()
        except ReachbenchError as error:
            state = None
            print(f"{self.path.name}: no snapshots for this run: {error}", file=sys.stderr)
        if state is None:
            self.period = None
            return
        self.last_size = write_snapshot(self.path, {**self.header, **self._progress(), "written_at": time.time()}, state)
        self.seconds_writing += time.perf_counter() - started
        self.written += 1
        self._last = time.monotonic()
        self._mark_passed = False
        if self._on_snapshot is not None:
            self._on_snapshot(self.path, self.written)
