"""Where finished logs and failure records of runs live, keyed by run id.

One flat directory serves every suite: the run id is a hash of the config, so a run
shared by two suites is computed once.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from harness.runlog.writer import log_path

RunStatus = Literal["done", "failed", "missing"]


@dataclass(frozen=True)
class ResultStore:
    root: Path

    def log(self, run_id: str) -> Path:
        return log_path(self.root, run_id)

    def failure(self, run_id: str) -> Path:
        return self.root / f"{run_id}.failed.json"

    def status(self, run_id: str) -> RunStatus:
        if self.log(run_id).exists():
            return "done"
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
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(payload, indent=2))
        tmp.replace(path)
        return path

    def clear_failure(self, run_id: str) -> None:
        self.failure(run_id).unlink(missing_ok=True)

    def read_failure(self, run_id: str) -> dict:
        return json.loads(self.failure(run_id).read_text())
