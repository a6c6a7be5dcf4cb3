"""The runs a report draws on: each expanded suite run with its log, or marked missing."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from harness.reports.metrics import RunData
from harness.reports.spec import Selection
from harness.runlog.reader import read_run
from harness.store import ResultStore
from harness.suite import Suite, SuiteRun, matches


@dataclass(frozen=True)
class LoadedRun:
    run: SuiteRun
    data: RunData | None
    provenance: dict[str, Any]
    wall_seconds: float | None = None  # the run's own wall time, where its log's summary says


@dataclass(frozen=True)
class Selected:
    found: list[LoadedRun]
    missing: list[SuiteRun]

    @property
    def expected(self) -> int:
        return len(self.found) + len(self.missing)


class SuiteData:
    """Reads each finished log of the suite once."""

    def __init__(self, suite: Suite, store: ResultStore) -> None:
        self.suite = suite
        self.runs: list[LoadedRun] = []
        for run in suite.runs:
            if store.status(run.run_id) != "done":  # missing, or corrupt: drawn as missing
                self.runs.append(LoadedRun(run, None, {}))
                continue
            log = read_run(store.log(run.run_id))
            data = RunData(log.episodes, log.evaluations, run.config.budget.max_steps(run.config.env.horizon))
            wall = log.summary.get("wall_seconds")
            self.runs.append(LoadedRun(
                run, data, json.loads(log.meta.get("provenance", "{}")), float(wall) if wall is not None else None,
            ))

    def select(self, selection: Selection) -> Selected:
        chosen = [r for r in self.runs if matches(r.run.selectors(), selection)]
        return Selected(
            found=[r for r in chosen if r.data is not None],
            missing=[r.run for r in chosen if r.data is None],
        )
