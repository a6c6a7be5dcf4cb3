"""Two results directories over the same suites: does B replicate A?

A seeded run repeats bit for bit only on the same kind of CPU (another one rounds
differently, and training amplifies it), so a rerun elsewhere is compared with the reference
as distributions over seeds, not log by log. Per run family (the same config but the seed)
that both directories have logs of, every per-run metric that the suites' figure tables and
claims' primary endpoints read is tested for equivalence within a margin: Schuirmann's two
one-sided Welch t tests at 5% (TOST; the 90% interval of mean(B) - mean(A) within
+-margin). A is the reference: a relative margin is a fraction of |mean of A|. A metric whose
values are equal seed by seed (copies, or a rerun on the same kind of CPU) is identical and
needs no test; the logs' sha256 say which runs repeated bit for bit.

Claims: each claim's verdict on A, and on B, where B's data are B's logs where it has them
and A's where it does not (a rerun of some of the runs changes only those), with Holm's
correction within each family as the report applies it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from reachbench.core.config import RunConfig, canonical_json, run_id_of
from reachbench.core.digest import file_sha256
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import Suite, SuiteRun, matches
from reachbench.reports.claims import ALPHA, ClaimResult, evaluate_claim
from reachbench.reports.data import LoadedRun, SuiteData, load_run
from reachbench.reports.export import table_metrics
from reachbench.reports.families import adjust_families
from reachbench.reports.inference import EQUIVALENCE_CONFIDENCE, Equivalence, welch_equivalence
from reachbench.reports.metrics import MetricSpec, compute_metric, metric_names
from reachbench.reports.report_spec import ClaimSpec, Declarations, Selection, load_declarations
from reachbench.runlog.reader import read_run_metadata
from reachbench.store.results_dir import ResultStore

Outcome = Literal["consistent", "inconsistent", "not comparable"]

#: Metrics whose per-run values are rates in [0, 1] (or a spread of 0/1 values): their
#: margin is absolute. Every other metric (returns, real steps, a return's variability) has
#: no fixed range, so its margin is relative to the reference's mean.
RATE_METRICS = frozenset(
    {
        "final_eval_success",
        "eval_success_auc",
        "reached_success",
        "eval_success_at_episode",
        "final_eval_reached",
        "eval_reached_auc",
        "eval_reached_at_episode",
        "success_variability",
        "episode_success_rate",
        "episode_reached_rate",
    }
)
#: Default margins: a success-type metric within 0.15 of its [0, 1] range; any other within
#: 20% of |mean of A|.
RATE_MARGIN = 0.15
RELATIVE_MARGIN = 0.2


def is_rate(metric: MetricSpec) -> bool:
    if metric.name == "episode_spread":
        return metric.episode_quantity() in ("success", "reached")
    return metric.name in RATE_METRICS


@dataclass(frozen=True)
class Margin:
    value: float
    relative: bool  # a fraction of |mean of A| rather than the metric's own units

    def in_units(self, reference_mean: float) -> float:
        return self.value * abs(reference_mean) if self.relative else self.value

    def describe(self, reference_mean: float) -> str:
        if not self.relative:
            return f"{self.value:g}"
        return f"{_num(self.in_units(reference_mean))} ({self.value:g}|A|)"


def margin_for(metric: MetricSpec, overrides: dict[str, float]) -> Margin:
    relative = not is_rate(metric)
    default = RELATIVE_MARGIN if relative else RATE_MARGIN
    return Margin(overrides.get(metric.name, default), relative)


def parse_margins(assignments: list[str]) -> dict[str, float]:
    """`--margin METRIC=VALUE` flags -> {metric name: value}; VALUE is in the metric's units
    for a success-type metric and a fraction of |mean of A| for any other."""
    allowed = metric_names()
    margins: dict[str, float] = {}
    for text in assignments:
        name, sep, raw = (part.strip() for part in text.partition("="))
        if not sep or name not in allowed:
            raise ReachbenchError(f"--margin {text!r}: expected METRIC=VALUE, METRIC one of {', '.join(allowed)}")
        try:
            value = float(raw)
        except ValueError:
            value = float("nan")
        if not (math.isfinite(value) and value > 0):
            kind = "the metric's units" if name in RATE_METRICS else "a fraction of |mean of A|"
            raise ReachbenchError(f"--margin {text!r}: VALUE must be a positive number ({kind} for {name})")
        margins[name] = value
    return margins


# --------------------------------------------------------------------------- run families


def family_key(config: RunConfig) -> str:
    """The config but its seed: runs with the same key differ only by seed."""
    return canonical_json({k: v for k, v in config.model_dump(mode="json").items() if k != "seed"})


@dataclass
class Family:
    key: str
    title: str  # the run's title and env spec, from the first suite that has it
    suites: list[str] = field(default_factory=list)
    runs: dict[str, SuiteRun] = field(default_factory=dict)  # by run id
    metrics: list[MetricSpec] = field(default_factory=list)


def declared_metrics(declarations: Declarations) -> Iterator[tuple[Selection, MetricSpec]]:
    """(selection, per-run metric) of every figure table's column and every claim's primary
    endpoint; a sweep metric (one value per seed from several runs) gives its per-run `of`."""
    for figure in declarations.figures:
        for panel in figure.panels:
            for curve in panel.curves:
                for metric in table_metrics(figure, curve.actor).values():
                    yield curve.select, metric
    for claim in declarations.claims:
        for index in claim.primary_checks():
            check = claim.checks[index]
            for side, selection in check.selections().items():
                metric = (check.worse_metric or check.metric) if side == "worse" else check.metric
                if not metric.per_run:
                    assert metric.of is not None, "a sweep metric names its per-run metric"
                    metric = metric.of
                yield selection, metric


def run_families(suites: list[Suite]) -> list[Family]:
    """The suites' runs by family (a run shared by suites once), each with the metrics that
    its figures and claims read, in the suites' order."""
    families: dict[str, Family] = {}
    for suite in suites:
        for run in suite.runs:
            key = family_key(run.config)
            family = families.setdefault(key, Family(key, f"{run.title} {run.config.env.label()}"))
            family.runs[run.run_id] = run
            if suite.name not in family.suites:
                family.suites.append(suite.name)
        for selection, metric in declared_metrics(load_declarations(suite)):
            for run in suite.runs:
                family = families[family_key(run.config)]
                if matches(run.selectors(), selection) and metric not in family.metrics:
                    family.metrics.append(metric)
    return list(families.values())


# --------------------------------------------------------------------------- loading both sides


def recorded_run_id(log: Path) -> str:
    """The run id of the config a log records (a log renamed, or edited, records another)."""
    return run_id_of(canonical_json(json.loads(read_run_metadata(log)["config"])))


class Side:
    """One results directory's logs of the suites' runs, each read once; a log that records
    another config than its name's is left out and said so."""

    def __init__(self, name: str, root: Path) -> None:
        self.name = name
        self.store = ResultStore(root)
        self.runs: dict[str, LoadedRun] = {}
        self.problems: list[str] = []

    def load(self, run: SuiteRun) -> LoadedRun:
        if run.run_id not in self.runs:
            self.runs[run.run_id] = self._read(run)
        return self.runs[run.run_id]

    def _read(self, run: SuiteRun) -> LoadedRun:
        if self.store.status(run.run_id) == "done":
            log = self.store.log(run.run_id)
            recorded = recorded_run_id(log)
            if recorded != run.run_id:
                self.problems.append(
                    f"{self.name}: {log} records another config (its run id is {recorded}), not {run.title} "
                    f"{run.config.env.label()} seed {run.config.seed}: left out"
                )
                return LoadedRun(run, None, {})
        return load_run(run, self.store)

    def sha256(self, run_id: str) -> str:
        return file_sha256(self.store.log(run_id))


# --------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class MetricComparison:
    family: Family
    metric: MetricSpec
    a: dict[int, float]  # seed -> value, seeds that have one
    b: dict[int, float]
    margin: Margin
    test: Equivalence | None
    outcome: Outcome
    reason: str

    @property
    def mean_a(self) -> float:
        return float(np.mean(list(self.a.values()))) if self.a else float("nan")

    @property
    def mean_b(self) -> float:
        return float(np.mean(list(self.b.values()))) if self.b else float("nan")


def _values(runs: list[LoadedRun], metric: MetricSpec) -> dict[int, float]:
    values = {}
    for run in runs:
        if run.data is not None and not math.isnan(value := compute_metric(run.data, metric)):
            values[run.run.config.seed] = value
    return values


def compare_metric(
    family: Family, metric: MetricSpec, runs_a: list[LoadedRun], runs_b: list[LoadedRun], margins: dict[str, float]
) -> MetricComparison | None:
    """The metric of one family on both sides; None when neither side's logs give it."""
    a, b = _values(runs_a, metric), _values(runs_b, metric)
    if not a and not b:
        return None
    margin = margin_for(metric, margins)
    row = lambda outcome, reason, test=None: MetricComparison(family, metric, a, b, margin, test, outcome, reason)  # noqa: E731
    if not a or not b:
        return row("not comparable", f"no value in {'A' if not a else 'B'} (too short, or a log that predates the metric)")
    common = a.keys() & b.keys()
    if common and all(a[s] == b[s] for s in common) and (a.keys() <= b.keys() or b.keys() <= a.keys()):
        return row("consistent", f"identical: equal values for the {len(common)} seed(s) both have")
    test = welch_equivalence(list(a.values()), list(b.values()), margin.in_units(float(np.mean(list(a.values())))))
    if math.isnan(test.p_value):
        return row("not comparable", f"a test needs >= 2 seeds on each side (A {len(a)}, B {len(b)})", test)
    if test.p_value <= ALPHA:
        return row("consistent", f"within the margin (TOST p {test.p_value:.2g})", test)
    low, high = test.interval.low, test.interval.high
    if low >= test.margin or high <= -test.margin:
        return row("inconsistent", f"differs: the interval lies outside +-{_num(test.margin)} (TOST p {test.p_value:.2g})", test)
    return row(
        "inconsistent",
        f"not shown equivalent: the interval crosses +-{_num(test.margin)} (TOST p {test.p_value:.2g}; more seeds may decide)",
        test,
    )


# --------------------------------------------------------------------------- claims


@dataclass(frozen=True)
class ClaimComparison:
    suite: str
    claim: ClaimSpec
    on_a: ClaimResult
    on_b: ClaimResult
    runs: int  # runs the claim's checks select
    from_b: int  # of them, those whose data on B are B's own logs

    @property
    def agrees(self) -> bool:
        return self.on_a.verdict == self.on_b.verdict


def _claim_runs(claim: ClaimSpec, suite: Suite) -> set[str]:
    return {
        run.run_id
        for check in claim.checks
        for selection in check.selections().values()
        for run in suite.runs
        if matches(run.selectors(), selection)
    }


def compare_claims(suites: list[Suite], side_a: Side, side_b: Side) -> list[ClaimComparison]:
    """Every claim's verdict on A and on B (B's logs where it has them, A's elsewhere)."""
    declared = [(suite, claim) for suite in suites for claim in load_declarations(suite).claims]
    data_a = {suite.path: SuiteData.from_runs(suite, [side_a.load(run) for run in suite.runs]) for suite in suites}
    data_b = {}
    for suite in suites:
        mixed = [b if (b := side_b.load(run)).data is not None else side_a.load(run) for run in suite.runs]
        data_b[suite.path] = SuiteData.from_runs(suite, mixed)
    on_a = adjust_families([evaluate_claim(claim, data_a[suite.path]) for suite, claim in declared])
    on_b = adjust_families([evaluate_claim(claim, data_b[suite.path]) for suite, claim in declared])
    compared = []
    for (suite, claim), result_a, result_b in zip(declared, on_a, on_b):
        runs = _claim_runs(claim, suite)
        from_b = sum(1 for run_id in runs if side_b.runs[run_id].data is not None)
        compared.append(ClaimComparison(suite.name, claim, result_a, result_b, len(runs), from_b))
    return compared


# --------------------------------------------------------------------------- the whole comparison


@dataclass
class Comparison:
    a: Path
    b: Path
    suites: list[Suite]
    rows: list[MetricComparison]
    #: Per compared family: (logs identical bit for bit, seeds whose logs both sides have).
    logs: dict[str, tuple[int, int]]
    only_a: list[Family]
    only_b: list[Family]
    claims: list[ClaimComparison]
    problems: list[str]

    @property
    def inconsistent(self) -> list[MetricComparison]:
        return [row for row in self.rows if row.outcome == "inconsistent"]

    @property
    def disagreeing(self) -> list[ClaimComparison]:
        return [c for c in self.claims if not c.agrees]

    @property
    def consistent(self) -> bool:
        """No metric inconsistent, no verdict changed, no log left out, and something compared."""
        compared = any(row.outcome != "not comparable" for row in self.rows)
        return compared and not self.inconsistent and not self.disagreeing and not self.problems


def compare(a: Path, b: Path, suites: list[Suite], margins: dict[str, float]) -> Comparison:
    for name, root in (("A", a), ("B", b)):
        if not root.is_dir():
            raise ReachbenchError(f"compare: {name} {root}: not a directory of run logs")
    side_a, side_b = Side("A", a), Side("B", b)
    rows: list[MetricComparison] = []
    logs: dict[str, tuple[int, int]] = {}
    only_a, only_b = [], []
    for family in run_families(suites):
        runs_a = [side_a.load(run) for run in family.runs.values()]
        runs_b = [side_b.load(run) for run in family.runs.values()]
        in_a, in_b = any(r.data is not None for r in runs_a), any(r.data is not None for r in runs_b)
        if in_a and not in_b:
            only_a.append(family)
        elif in_b and not in_a:
            only_b.append(family)
        if not (in_a and in_b):
            continue
        both = [ra.run.run_id for ra, rb in zip(runs_a, runs_b) if ra.data is not None and rb.data is not None]
        logs[family.key] = (sum(1 for run_id in both if side_a.sha256(run_id) == side_b.sha256(run_id)), len(both))
        for metric in family.metrics:
            row = compare_metric(family, metric, runs_a, runs_b, margins)
            if row is not None:
                rows.append(row)
    claims = compare_claims(suites, side_a, side_b)
    return Comparison(a, b, suites, rows, logs, only_a, only_b, claims, side_a.problems + side_b.problems)


# --------------------------------------------------------------------------- printing


def _num(value: float) -> str:
    """Three significant digits, but whole numbers of real steps in full (1000, not 1e+03)."""
    if math.isnan(value):
        return "n/a"
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def _interval(test: Equivalence | None) -> str:
    if test is None or math.isnan(test.interval.low):
        return "-"
    signed = lambda value: ("+" if value > 0 else "") + _num(value)  # noqa: E731
    i = test.interval
    return f"{signed(i.estimate)} [{signed(i.low)}, {signed(i.high)}]"


def _seeds(values: dict[int, float]) -> str:
    return str(len(values))


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> list[str]:
    widths = [max(len(cell) for cell in column) for column in zip(header, *rows)]
    line = lambda cells: "  ".join(cell.ljust(width) for cell, width in zip(cells, widths)).rstrip()  # noqa: E731
    return [line(header), line(tuple("-" * w for w in widths)), *(line(row) for row in rows)]


METRIC_HEADER = (
    "family",
    "metric",
    "seeds A/B",
    "mean A",
    "mean B",
    f"B - A ({EQUIVALENCE_CONFIDENCE:.0%} interval)",
    "margin",
    "same logs",
    "result",
)
CLAIM_HEADER = ("claim", "suite", "verdict on A", "verdict on B", "B's runs", "result")


def describe(comparison: Comparison) -> list[str]:
    """The comparison as lines of text: what was compared and how, the metric table, the claims, the result."""
    c = comparison
    profile = {s.profile for s in c.suites} - {None}
    lines = [
        f"A (the reference): {c.a}",
        f"B: {c.b}",
        f"suites: {', '.join(s.name for s in c.suites)}" + (f" (profile {', '.join(sorted(profile))})" if profile else ""),
        f"run families: {len(c.logs)} with logs in both, {len(c.only_a)} in A only, {len(c.only_b)} in B only "
        "(only those in both are compared)",
        f"consistent: equal values seed by seed (identical), or the {EQUIVALENCE_CONFIDENCE:.0%} Welch t interval of "
        "mean(B) - mean(A) within +-margin (two one-sided tests at 5%)",
        f"margins: success-type metrics {RATE_MARGIN:g}, others {RELATIVE_MARGIN:g} x |mean of A| (--margin METRIC=VALUE); "
        "same logs: seeds whose logs are identical bit for bit (sha256)",
        "",
    ]
    rows = []
    for row in c.rows:
        same, both = c.logs[row.family.key]
        rows.append(
            (
                row.family.title,
                row.metric.describe(),
                f"{_seeds(row.a)}/{_seeds(row.b)}",
                _num(row.mean_a),
                _num(row.mean_b),
                _interval(row.test),
                row.margin.describe(row.mean_a),
                f"{same}/{both}",
                f"{row.outcome}: {row.reason}",
            )
        )
    lines += _table(METRIC_HEADER, rows) if rows else ["no run family has logs in both A and B: nothing to compare"]
    lines += [
        "",
        "claims: the verdict on A, and on B with B's logs where it has them and A's elsewhere "
        "(Holm's correction within each family, as in the report)",
    ]
    listed = [cc for cc in c.claims if cc.from_b or not cc.agrees]
    claim_rows = [
        (
            cc.claim.id,
            cc.suite,
            cc.on_a.verdict,
            cc.on_b.verdict,
            f"{cc.from_b}/{cc.runs}",
            "same verdict" if cc.agrees else "VERDICT DIFFERS",
        )
        for cc in listed
    ]
    lines += _table(CLAIM_HEADER, claim_rows) if claim_rows else ["  no claim selects a run of B"]
    if unlisted := len(c.claims) - len(listed):
        lines.append(f"  {unlisted} other claim(s) select no run of B: the same data, the same verdict")
    lines += [f"problem: {problem}" for problem in c.problems]
    lines.append("")
    lines.append(_result_line(c))
    return lines


def _result_line(c: Comparison) -> str:
    counts = {o: sum(1 for r in c.rows if r.outcome == o) for o in get_args(Outcome)}
    tally = f"{counts['consistent']} consistent, {counts['inconsistent']} inconsistent, {counts['not comparable']} not comparable"
    if c.consistent:
        claims = f"{len(c.claims)} claim{'' if len(c.claims) == 1 else 's'}"
        return f"result: consistent ({tally}; {claims}, every verdict the same)"
    reasons = []
    if c.inconsistent:
        reasons.append(f"{len(c.inconsistent)} metric(s) inconsistent")
    if c.disagreeing:
        reasons.append(f"verdicts differ for {', '.join(cc.claim.id for cc in c.disagreeing)}")
    if c.problems:
        reasons.append(f"{len(c.problems)} log(s) left out")
    if not any(r.outcome != "not comparable" for r in c.rows):
        reasons.append("nothing comparable")
    return f"result: INCONSISTENT: {'; '.join(reasons)} ({tally})"
