"""What a report holds, ready for its pages: per suite, each figure with its images, table,
CSV files, runs, pictures and claims; and the lines both pages print about them."""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from reachbench.core.provenance import provenance
from reachbench.core.suite import Suite
from reachbench.reports.claims import CheckResult, ClaimResult
from reachbench.reports.data import LoadedRun, SuiteData
from reachbench.reports.diagnosis import diagnose
from reachbench.reports.pictures import CurvePicture
from reachbench.reports.plots import RAGGED_NOTE
from reachbench.reports.report_spec import FAMILIES, FigureSpec
from reachbench.reports.runs import CurveRuns


@dataclass
class FigureSection:
    suite: Suite
    figure: FigureSpec
    images: list[Path]
    header: tuple[str, ...]
    rows: list[tuple[str, ...]]
    claims: list[ClaimResult]
    profile: list[Path]
    ragged: bool = False
    csvs: list[Path] = field(default_factory=list)  # seeds, curves
    runs: list[CurveRuns] = field(default_factory=list)
    provenance_note: str = ""  # set when the figure's runs come from several commits or versions
    pictures: list[CurvePicture] = field(default_factory=list)  # empty: pictures were not asked for

    @property
    def caption(self) -> str:
        return " ".join(part for part in (self.figure.caption.strip(), RAGGED_NOTE if self.ragged else "") if part)


@dataclass
class SuiteSection:
    suite: Suite
    data: SuiteData
    figures: list[FigureSection]
    other_claims: list[ClaimResult]
    difference_plots: dict[str, Path]  # claim id -> its per-seed differences plot (png)
    log_links: dict[str, str] = field(default_factory=dict)  # done run id -> its MCAP file, relative to the report


#: The log manifest (`reachbench.reports.export.write_log_manifest`), relative to the report.
LOG_MANIFEST = "data/logs.csv"
#: The pilot's log manifest, beside it when a report sets a pilot's verdicts beside its own.
PILOT_LOG_MANIFEST = "data/pilot-logs.csv"


def provenance_lines(sections: list[SuiteSection], made: dict | None = None) -> list[str]:
    """The report's provenance; `made` is the rendering code's (`reachbench.core.provenance`), taken
    before the report writes anything (its own outputs would make a clean tree look dirty)."""
    versions: dict[str, set[str]] = {}
    commits: set[str] = set()
    for section in sections:
        for run in section.data.runs:
            for name, version in run.provenance.get("versions", {}).items():
                versions.setdefault(name, set()).add(version)
            if run.provenance.get("git_commit"):
                commits.add(run.provenance["git_commit"])
    made = made or provenance()
    runs = {r.run.run_id: r for section in sections for r in section.data.runs}
    seeds = sorted({r.run.config.seed for r in runs.values()})
    done = sum(r.data is not None for r in runs.values())
    return [
        f"Made {time.strftime('%Y-%m-%d %H:%M:%S %Z')} at git commit {made['git_commit']} (Python {made['python']}).",
        f"Runs were made at git commit(s): {', '.join(sorted(commits)) or 'none'}.",
        "Versions in the run logs: "
        + (", ".join(f"{k} {'/'.join(sorted(v))}" for k, v in sorted(versions.items())) or "none")
        + ".",
        f"{done} of {len(runs)} runs done (a run shared by suites counted once); seeds {', '.join(map(str, seeds)) or 'none'}; "
        f"every run's id, seed, commit and the sha256 of its log: {LOG_MANIFEST}.",
        _cpus(list(runs.values())),
        _run_time(list(runs.values())),
    ]


def _cpus(runs: list[LoadedRun]) -> str:
    counts = Counter(str(r.provenance.get("cpu", {}).get("model") or "not recorded") for r in runs if r.data is not None)
    listed = ", ".join(f"{model} ({n} runs)" for model, n in sorted(counts.items())) or "none"
    return f"CPUs in the run logs: {listed}; a seeded run repeats bit for bit only on the same CPU."


def _run_time(runs: list[LoadedRun]) -> str:
    walls = [r.wall_seconds for r in runs if r.wall_seconds is not None]
    if not walls:
        return "Run time: no log of these runs records its wall time."
    return (
        f"Run time: {sum(walls) / 3600:.1f} h summed over the {len(walls)} logs that record it "
        f"(each run's wall time as its worker saw it; the longest {max(walls) / 3600:.2f} h)."
    )


def claim_notes(result: ClaimResult) -> list[str]:
    """The verdict's numbers (family, adjusted p, direction), why a claim that does not hold
    does not, why its primary endpoint reads the paper that way, and the setup differences
    and caveats its suite names."""
    notes = [
        f"primary endpoint ({result.claim.family_name} family of {result.family_size}): one-sided p {result.p_holds:.3g} "
        f"for holds, {result.p_fails:.3g} for fails; Holm-adjusted {result.adjusted_p_holds:.3g} and "
        f"{result.adjusted_p_fails:.3g}"
    ]
    diagnosis = diagnose(result)
    if diagnosis is not None:
        notes.append(f"why not holds: {diagnosis.label}: {diagnosis.text}")
    if result.claim.rationale:
        notes.append("why this endpoint: " + " ".join(result.claim.rationale.split()))
    if result.claim.setup_differences:
        notes.append("setup differences from the paper: " + "; ".join(result.claim.setup_differences))
    if result.claim.caveats:
        notes.append("caveats: " + "; ".join(result.claim.caveats))
    return notes


def check_role(check: CheckResult) -> str:
    """`primary` or `secondary (does not decide the verdict)`."""
    return "primary" if check.primary else "secondary (does not decide the verdict)"


def all_claims(sections: list[SuiteSection]) -> list[ClaimResult]:
    return [c for s in sections for f in s.figures for c in f.claims] + [c for s in sections for c in s.other_claims]


def family_counts(results: list[ClaimResult]) -> str:
    """`The paper's results: 3 holds, 1 fails, 10 inconclusive (of 14); ...`, family by family."""
    parts = []
    for family, heading in FAMILIES.items():
        chosen = [r for r in results if r.claim.family_name == family]
        if chosen:
            counts = ", ".join(f"{sum(r.verdict == v for r in chosen)} {v}" for v in ("holds", "fails", "inconclusive"))
            parts.append(f"{heading}: {counts} (of {len(chosen)})")
    return "; ".join(parts) or "no claims"


def verdict_counts(sections: list[SuiteSection]) -> str:
    return family_counts(all_claims(sections))


RUNS_HEADER = ("run id", "label", "env", "seed", "status")


def runs_table(section: SuiteSection) -> list[tuple[str, ...]]:
    return [
        (r.run.run_id, r.run.title, r.run.config.env.label(), str(r.run.config.seed), "done" if r.data else "MISSING")
        for r in section.data.runs
    ]


CURVE_RUNS_HEADER = ("panel", "curve", "algorithm", "env", "params (not default)", "runs done", "run logs (MCAP)")


def picture_note(picture: CurvePicture) -> str:
    """What a picture shows, or why there is none."""
    if picture.run is None:
        return f"no pictures for this curve ({picture.reason})"
    if picture.rendering is None:
        return f"no pictures for this run ({picture.reason})"
    reached = sum(picture.rendering.reached)
    return (
        f"{picture.rendering.sim}, final policy on evaluation goals {', '.join(map(str, picture.rendering.goals))}: "
        f"reached {reached} of {len(picture.rendering.reached)}"
    )
