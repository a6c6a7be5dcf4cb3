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
from typing import Literal

from harness.runlog.writer import CORRUPT_SUFFIX, is_complete_log, log_path

# corrupt: a finished log's name on a file that is not a whole MCAP file (a disk or copy
# accident, since logs are published whole); it is set aside and the run is redone.
RunStatus = Literal["done", "failed", "missing", "corrupt"]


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
        if self.failure(run_id).exists():
            return "failed"
        return "missing"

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
