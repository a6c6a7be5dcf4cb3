"""Where finished logs and failure records of runs live, keyed by run id.

One flat directory serves every suite: the run id is a hash of the config, so a run
shared by two suites is computed once.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from reachbench.runlog.files import (
    CORRUPT_SUFFIX,
    PARTIAL_SUFFIX,
    is_complete_log,
    log_path,
    owner_alive,
    partial_owner,
    progress_path_for,
    read_progress,
)
from reachbench.store.snapshot import SnapshotRefused, read_header, snapshot_path

# corrupt: a finished log's name on a file that is not a whole MCAP file (a disk or copy
# accident, since logs are published whole); it is set aside and the run is redone.
# running: a live process of this host writes its partial log; `run` leaves it to that process.
RunStatus = Literal["done", "running", "failed", "missing", "corrupt"]


def fraction_done(progress: dict[str, Any]) -> float | None:
    """The part of its budget a run has done by a progress file or a snapshot header (its
    episodes or steps, as the budget counts); None where it does not say."""
    for done, budget in (("episodes", "budget_episodes"), ("real_steps", "budget_steps")):
        if isinstance(progress.get(budget), int) and progress[budget] > 0 and isinstance(progress.get(done), int):
            return min(max(progress[done] / progress[budget], 0.0), 1.0)
    return None


@dataclass(frozen=True)
class InFlight:
    """A partial log of a run and what its progress file says (None: the writer predates
    progress files, or has not written one yet)."""

    pid: int | None
    host: str
    alive: bool | None  # None: another host's process, which this host cannot see
    progress: dict[str, Any] | None

    def fraction_done(self) -> float | None:
        """The part of its budget the run has done (its episodes or steps, as the budget counts),
        or None when its progress file does not say."""
        return fraction_done(self.progress or {})

    def describe(self, now: float | None = None) -> str:
        """`85/300 episodes, last evaluation 40% at step 8000, 12 min in, pid 28315@vm`."""
        owner = f"pid {self.pid}@{self.host}" + ("" if self.alive is not None else " (another host: not checked)")
        if self.progress is None:
            return owner
        p = self.progress
        parts = []
        if isinstance(p.get("resumed_from_step"), int):
            parts.append(f"resumed from its snapshot at step {p['resumed_from_step']}")
        if p.get("budget_episodes"):
            parts.append(f"{p.get('episodes', 0)}/{p['budget_episodes']} episodes")
        if p.get("budget_steps"):
            parts.append(f"{p.get('real_steps', 0)}/{p['budget_steps']} steps")
        elif not p.get("budget_episodes"):
            parts.append(f"{p.get('real_steps', 0)} steps")
        evaluation = p.get("last_evaluation")
        if evaluation:
            parts.append(f"last evaluation {evaluation['success_rate']:.0%} at step {evaluation['step']}")
        if isinstance(p.get("started_at"), (int, float)):
            minutes = ((now if now is not None else time.time()) - p["started_at"]) / 60
            parts.append(f"{minutes:.0f} min in")
        return ", ".join(parts + [owner])


@dataclass(frozen=True)
class ResultStore:
    root: Path

    def log(self, run_id: str) -> Path:
        return log_path(self.root, run_id)

    def failure(self, run_id: str) -> Path:
        return self.root / f"{run_id}.failed.json"

    def status(self, run_id: str) -> RunStatus:
        log = self.log(run_id)
        if log.exists():
            return "done" if is_complete_log(log) else "corrupt"
        # Before the failure record: a process may be retrying a run that failed.
        if any(flight.alive for flight in self.in_flight(run_id)):
            return "running"
        if self.failure(run_id).exists():
            return "failed"
        return "missing"

    def in_flight(self, run_id: str) -> list[InFlight]:
        """The partial logs of a run whose process is alive, or may be (on another host).
        With a live owner on this host the run is `running` to `status`, and `run` leaves it
        to that process; another host's process cannot be checked from here (it may have
        died), so its run stays `missing` and a `run` here would compute it too."""
        found = []
        for partial in sorted(self.root.glob(f"{run_id}.*{PARTIAL_SUFFIX}")):
            pid, host = partial_owner(partial, run_id)
            progress = read_progress(progress_path_for(partial))
            alive = owner_alive(pid, host, (progress or {}).get("owner_started"))
            if alive is False:
                continue
            found.append(InFlight(pid, host, alive, progress))
        return found

    def snapshot(self, run_id: str) -> dict[str, Any] | None:
        """The header of the run's snapshot (how far it got: `real_steps`, `episodes`), or
        None where it has none that can be read; whether it will be resumed from is decided
        by the run, which checks the code version and the payload."""
        path = snapshot_path(self.root, run_id)
        if not path.exists():
            return None
        try:
            return read_header(path)
        except (OSError, SnapshotRefused):
            return None

    def snapshot_done(self, run_id: str, code: str) -> float | None:
        """The part of its budget the run's snapshot has done, where that snapshot was written
        by `code` (`reachbench.store.snapshot.code_version`); None where it has none a run of
        this code resumes from (another code version's is refused: the run starts over)."""
        header = self.snapshot(run_id)
        if header is None or header.get("code_version") != code:
            return None
        return fraction_done(header)

    def record_failure(self, run_id: str, label: str, config_json: str, error: str) -> Path:
        path = self.failure(run_id)
        self.root.mkdir(parents=True, exist_ok=True)
        payload = {
            "run_id": run_id,
            "label": label,
            "config": json.loads(config_json),
            "error": error,
            "when": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        # A temporary name of its own: runners on several hosts may record the same failure.
        fd, tmp = tempfile.mkstemp(dir=self.root, prefix=f".{run_id}.", suffix=".tmp")
        with os.fdopen(fd, "w") as stream:
            stream.write(json.dumps(payload, indent=2))
        os.replace(tmp, path)
        return path

    def set_aside(self, run_id: str) -> Path:
        """Move a corrupt log out of the way (kept for inspection, never deleted)."""
        log = self.log(run_id)
        target = self.root / f"{run_id}{CORRUPT_SUFFIX}"
        if target.exists():
            target = self.root / f"{run_id}.{time.strftime('%Y%m%dT%H%M%S')}{CORRUPT_SUFFIX}"
        log.rename(target)
        return target

    def clear_failure(self, run_id: str) -> None:
        self.failure(run_id).unlink(missing_ok=True)

    def read_failure(self, run_id: str) -> dict:
        return json.loads(self.failure(run_id).read_text())
