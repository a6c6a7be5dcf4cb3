"""The runs a report draws on: each expanded suite run with its log, or marked missing."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from reachbench.core.suite import Suite, SuiteRun, matches
from reachbench.reports.metrics import RunData
from reachbench.reports.report_spec import Selection
from reachbench.runlog.reader import read_run
from reachbench.store.results_dir import ResultStore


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


def load_run(run: SuiteRun, store: ResultStore) -> LoadedRun:
    """The run with its finished log, or without data when it has none (missing, or corrupt:
    drawn as missing)."""
    if store.status(run.run_id) != "done":
        return LoadedRun(run, None, {})
    log = read_run(store.log(run.run_id))
    data = RunData(log.episodes, log.evaluations, run.config.budget.max_steps(run.config.env.horizon))
    wall = log.summary.get("wall_seconds")
    return LoadedRun(run, data, json.loads(log.meta.get("provenance", "{}")), float(wall) if wall is not None else None)


class SuiteData:
    """Reads each finished log of the suite once."""

    def __init__(self, suite: Suite, store: ResultStore) -> None:
        self.suite = suite
        self.runs: list[LoadedRun] = [load_run(run, store) for run in suite.runs]

    @classmethod
    def from_runs(cls, suite: Suite, runs: list[LoadedRun]) -> SuiteData:
        """The suite's data from runs loaded elsewhere (one per run of the suite, in its order),
        e.g. a mix of two results directories."""
        if [r.run.run_id for r in runs] != [r.run_id for r in suite.runs]:
            raise ValueError("from_runs needs one loaded run per run of the suite, in the suite's order")
        data = cls.__new__(cls)
        data.suite, data.runs = suite, list(runs)
        return data

    def select(self, selection: Selection) -> Selected:
        chosen = [r for r in self.runs if matches(r.run.selectors(), selection)]
        return Selected(
            found=[r for r in chosen if r.data is not None],
            missing=[r.run for r in chosen if r.data is None],
        )
