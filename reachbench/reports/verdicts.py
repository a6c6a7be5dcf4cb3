"""The claims of a report's suites evaluated on their logs, Holm-adjusted together; and the
same for a pilot, another profile of the same suites (an exploratory run on other seeds), so
that its verdicts can stand beside the ones that count.

A pilot's verdicts are evaluated exactly as the report's own: the same claims, the same
primary endpoints, Holm within the same families. Only the runs differ: the pilot profile's
seeds and budgets, read from the pilot's results directory.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import Suite
from reachbench.reports.claims import ClaimResult, evaluate_claim
from reachbench.reports.data import SuiteData
from reachbench.reports.families import adjust_families
from reachbench.reports.report_spec import Declarations, load_declarations
from reachbench.store.results_dir import ResultStore


def unique_declarations(suites: list[Suite]) -> dict[Path, Declarations]:
    """Each suite's declarations, refusing a figure or claim id that two suites declare: their
    images and CSV files share one directory and would overwrite each other."""
    declared: dict[Path, Declarations] = {}
    owners: dict[tuple[str, str], Path] = {}
    for suite in suites:
        declared[suite.path] = declarations = load_declarations(suite)
        ids = [("figure", f.id) for f in declarations.figures] + [("claim", c.id) for c in declarations.claims]
        for kind, name in ids:
            first = owners.setdefault((kind, name), suite.path)
            if first != suite.path:
                raise ReachbenchError(
                    f"{suite.path}: {kind} id {name!r} is also declared in {first}; a report of both needs distinct ids"
                )
    return declared


def adjusted_claims(
    suites: list[Suite], declared: dict[Path, Declarations], datas: dict[Path, SuiteData]
) -> dict[Path, list[ClaimResult]]:
    """Every suite's claims, in declaration order, Holm-adjusted over each family's claims of
    all the suites together."""
    raw = [evaluate_claim(claim, datas[suite.path]) for suite in suites for claim in declared[suite.path].claims]
    adjusted = iter(adjust_families(raw))
    return {suite.path: [next(adjusted) for _ in declared[suite.path].claims] for suite in suites}


@dataclass(frozen=True)
class PilotEvidence:
    """The pilot's verdicts by claim id, with what they were computed from."""

    profile: str
    results: dict[str, ClaimResult]
    seeds: tuple[int, ...]
    runs_done: int
    runs: int  # of the pilot profile's suites, a run shared by suites counted once
    data: tuple[SuiteData, ...]  # its runs, for the pilot's own log manifest
    store: ResultStore


def pilot_evidence(suites: list[Suite], store: ResultStore) -> PilotEvidence:
    """The claims of `suites` (loaded with the pilot's profile) evaluated on `store`'s logs."""
    profiles = {suite.profile for suite in suites}
    if len(profiles) != 1 or None in profiles:
        raise ReachbenchError(f"a pilot is one named profile of the suites (got {sorted(map(str, profiles))})")
    declared = unique_declarations(suites)
    datas = {suite.path: SuiteData(suite, store) for suite in suites}
    results = {r.claim.id: r for claims in adjusted_claims(suites, declared, datas).values() for r in claims}
    loaded = {r.run.run_id: r for data in datas.values() for r in data.runs}
    seeds = tuple(sorted({r.run.config.seed for r in loaded.values() if r.data is not None}))
    done = sum(r.data is not None for r in loaded.values())
    return PilotEvidence(str(profiles.pop()), results, seeds, done, len(loaded), tuple(datas.values()), store)
