"""Evaluating a paper claim against the runs: holds, fails or inconclusive, with a p-value.

Every check reduces to a one-sided exact test in the claim's direction:

- a threshold (`select` at_least / at_most a bound): the exact sign-flip test of the
  per-seed values against the bound;
- a comparison whose two sides have the same seeds: runs of one seed share their warm-up
  data and evaluation goals, so the test is paired, the exact sign-flip test on the per-seed
  differences (oriented so that larger is better, shifted by the claim's margin);
- a comparison of sides with different seeds: the exact permutation test over the pooled runs.

Steps to a level are censored at the budget plus one evaluation period, and every censored
value sits at that horizon: so the per-seed value is min(T, horizon), known for every seed,
and a test on it compares restricted mean times to the level (survival analysis's RMST)
without treating a censored seed as anything but what it is.

A claim's primary checks decide its verdict (`ClaimSpec.primary_checks`); the rest are
secondary evidence. `evaluate_claim` gives the verdict of a claim on its own (a family of
one); `reachbench.reports.families` corrects it for the other claims of its family (Holm).
Nothing here draws random numbers: the same logs always give the same verdicts.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from reachbench.core.suite import matches
from reachbench.reports.data import LoadedRun, Selected, SuiteData
from reachbench.reports.inference import (
    Interval,
    TestResult,
    paired_sign_flip,
    restricted_mean,
    t_interval,
    unpaired_permutation,
    welch_interval,
)
from reachbench.reports.metrics import MetricSpec, censoring_horizon, compute_metric, higher_is_better, is_censored
from reachbench.reports.report_spec import CheckSpec, ClaimSpec

Verdict = Literal["holds", "fails", "inconclusive"]
Lean = Literal["holds", "fails", "neither"]
MIN_SEEDS = 2
#: The level of every test, after Holm's correction within a claim's family.
ALPHA = 0.05


@dataclass(frozen=True)
class Sample:
    """A metric over a selection: one value per seed that has one."""

    values: np.ndarray
    seeds: np.ndarray  # the seed of each value
    censored: int = 0  # values that sit at the censoring horizon (never reached the level)
    without_value: int = 0  # runs (or seeds, for a sweep metric) whose log gives no value
    horizon: float | None = None  # where censored values sit (the largest over the runs)

    def notes(self, side: str) -> list[str]:
        notes = []
        if self.censored:
            notes.append(f"{side}: {self.censored} of {len(self.values)} censored at {self.horizon:g}")
        if self.without_value:
            notes.append(f"{side}: {self.without_value} without a value (too short, or a log that predates the metric)")
        return notes

    def capped(self, horizon: float | None) -> Sample:
        """The sample restricted at `horizon` (min(T, horizon)): two sides censored at
        different budgets are compared up to the smaller one."""
        if horizon is None or self.horizon is None or horizon >= self.horizon:
            return self
        values = np.minimum(self.values, horizon)
        return Sample(values, self.seeds, int(np.sum(values >= horizon)), self.without_value, horizon)


@dataclass(frozen=True)
class CheckResult:
    """One check: its exact test in the claim's direction and in the opposite one."""

    description: str
    verdict: Verdict  # at the unadjusted level ALPHA (the claim's verdict is adjusted)
    reason: str
    seeds: dict[str, int]
    primary: bool = True
    comparison: bool = False
    paired: bool = False
    #: The test of the claim's direction (holds) and of the opposite one (fails).
    test: TestResult | None = None
    p_holds: float = float("nan")
    p_fails: float = float("nan")
    #: The oriented effect beyond the claim's bound or margin (> 0 leans holds), its
    #: per-seed spread, and (paired or threshold) how many seeds lean each way.
    effect: float = float("nan")
    spread: float = float("nan")
    lean_holds: int = 0
    lean_fails: int = 0
    #: The estimate in the metric's own units: the mean (threshold) or the mean difference
    #: better - worse (comparison), with a t interval.
    estimate: Interval | None = None
    #: Per-seed oriented differences (paired) or values minus the bound (threshold), for the plot.
    differences: np.ndarray = field(default_factory=lambda: np.zeros(0))
    without_value: int = 0
    #: Runs a side selects that the suite's profile leaves out (`profiles.<name>.exclude`).
    not_run: int = 0

    @property
    def lean(self) -> Lean:
        if np.isnan(self.effect) or self.effect == 0:
            return "neither"
        return "holds" if self.effect > 0 else "fails"


@dataclass(frozen=True)
class ClaimResult:
    claim: ClaimSpec
    verdict: Verdict
    checks: list[CheckResult]
    missing_runs: list[str] = field(default_factory=list)
    #: The primary endpoint's p-values (intersection-union over its checks for holds, a
    #: Bonferroni union for fails) before and after Holm within the family.
    p_holds: float = float("nan")
    p_fails: float = float("nan")
    adjusted_p_holds: float = float("nan")
    adjusted_p_fails: float = float("nan")
    family_size: int = 1
    #: Seeds per side for 80% power at the family's Holm level in the direction the estimate
    #: leans; None when the cap cannot reach it, 0 when the verdict needs no more seeds.
    seeds_needed: int | None = 0
    seeds_cap: int = 20

    @property
    def primary(self) -> list[CheckResult]:
        return [self.checks[k] for k in self.claim.primary_checks()]

    @property
    def lean(self) -> Lean:
        leans = {c.lean for c in self.primary}
        if "fails" in leans:
            return "fails"
        return "holds" if leans == {"holds"} else "neither"

    @property
    def p_value(self) -> float:
        """The adjusted p-value of the verdict's direction (of the lean, when inconclusive)."""
        return self.adjusted_p_fails if self.lean == "fails" else self.adjusted_p_holds

    def deciding_check(self) -> CheckResult:
        """The primary check that decides the lean: the first leaning fails, else the weakest."""
        leaning_fails = [c for c in self.primary if c.lean == "fails"]
        if leaning_fails:
            return leaning_fails[0]
        return max(self.primary, key=lambda c: _nan_to_one(c.p_holds))


def _nan_to_one(p: float) -> float:
    return 1.0 if np.isnan(p) else p


def _per_run_sample(runs: list[LoadedRun], metric: MetricSpec) -> Sample:
    rows = []
    horizons = []
    for run in runs:
        if run.data is None:
            continue
        value = compute_metric(run.data, metric)
        horizon = censoring_horizon(run.data, metric)
        if horizon is not None:
            horizons.append(horizon)
        rows.append((run.run.config.seed, value, is_censored(run.data, metric)))
    kept = [(s, v, c) for s, v, c in rows if not np.isnan(v)]
    return Sample(
        values=np.array([v for _, v, _ in kept], dtype=float),
        seeds=np.array([s for s, _, _ in kept], dtype=int),
        censored=sum(1 for _, _, c in kept if c),
        without_value=len(rows) - len(kept),
        horizon=max(horizons) if horizons else None,
    )


def _sweep_by_seed(runs: list[LoadedRun], metric: MetricSpec) -> dict[int, list[tuple[float, float]]]:
    """Per seed, (param value, `of` metric) of each of its runs that has a value."""
    assert metric.param is not None and metric.of is not None
    by_seed: dict[int, list[tuple[float, float]]] = defaultdict(list)
    for run in runs:
        if run.data is not None:
            value = compute_metric(run.data, metric.of)
            if not np.isnan(value):
                by_seed[run.run.config.seed].append((float(run.run.config.params[metric.param]), value))
    return by_seed


def param_to_reach_sample(runs: list[LoadedRun], metric: MetricSpec) -> Sample:
    """Per seed, the smallest `params.<param>` among its runs whose `of` metric reaches
    `level`; a seed that never does is censored at twice the largest value tried."""
    assert metric.level is not None
    by_seed = _sweep_by_seed(runs, metric)
    tried = [param for pairs in by_seed.values() for param, _ in pairs]
    ceiling = 2.0 * max(tried) if tried else float("nan")
    values, censored = [], 0
    for seed in sorted(by_seed):
        reaching = [param for param, value in by_seed[seed] if value >= metric.level]
        values.append(min(reaching) if reaching else ceiling)
        censored += 0 if reaching else 1
    seeds = {r.run.config.seed for r in runs if r.data is not None}
    return Sample(
        np.array(values, dtype=float),
        np.array(sorted(by_seed), dtype=int),
        censored,
        without_value=len(seeds) - len(by_seed),
        horizon=ceiling if tried else None,
    )


def param_mean_sample(runs: list[LoadedRun], metric: MetricSpec) -> Sample:
    """Per seed, the mean of the `of` metric over its runs of the sweep (the area under the
    metric-against-param curve, one point per value tried). A seed missing a value of the
    sweep has no value: its mean would be over other points."""
    by_seed = _sweep_by_seed(runs, metric)
    points = {param for pairs in by_seed.values() for param, _ in pairs}
    complete = {seed: pairs for seed, pairs in by_seed.items() if {p for p, _ in pairs} == points}
    seeds = {r.run.config.seed for r in runs if r.data is not None}
    return Sample(
        np.array([np.mean([v for _, v in complete[s]]) for s in sorted(complete)], dtype=float),
        np.array(sorted(complete), dtype=int),
        without_value=len(seeds) - len(complete),
    )


def metric_sample(selected: Selected, metric: MetricSpec) -> Sample:
    if metric.name == "param_to_reach":
        return param_to_reach_sample(selected.found, metric)
    if metric.name == "param_mean":
        return param_mean_sample(selected.found, metric)
    return _per_run_sample(selected.found, metric)


def metric_values(selected: Selected, metric: MetricSpec) -> np.ndarray:
    return metric_sample(selected, metric).values


def _describe(selection: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in selection.items())


def _too_few(samples: dict[str, Sample]) -> str | None:
    short = [f"{name}: {len(s.values)} seed(s)" for name, s in samples.items() if len(s.values) < MIN_SEEDS]
    return f"needs >= {MIN_SEEDS} seeds per side ({'; '.join(short)})" if short else None


def _not_run(data: SuiteData, selections: list) -> int:
    """Runs the selections name that the suite's profile leaves out."""
    return sum(1 for run in data.suite.excluded if any(matches(run.selectors(), s) for s in selections))


def _with_notes(reason: str, notes: list[str]) -> str:
    return f"{reason} ({'; '.join(notes)})" if notes else reason


def _verdict(p_holds: float, p_fails: float) -> Verdict:
    if p_holds <= ALPHA:
        return "holds"
    return "fails" if p_fails <= ALPHA else "inconclusive"


def _fmt_p(p: float) -> str:
    return "n/a" if np.isnan(p) else f"{p:.3g}"


def _one_sample(differences: np.ndarray, shift: float) -> tuple[TestResult, TestResult]:
    return paired_sign_flip(differences, "greater", shift=shift), paired_sign_flip(differences, "less", shift=shift)


def _threshold(check: CheckSpec, data: SuiteData, primary: bool) -> CheckResult:
    assert check.select is not None
    metric = check.metric
    sample = metric_sample(data.select(check.select), metric)
    bound = check.at_least if check.at_least is not None else check.at_most
    assert bound is not None
    relation = ">=" if check.at_least is not None else "<="
    description = f"{metric.describe()} of [{_describe(check.select)}] {relation} {bound:g}"
    seeds = {"select": len(sample.values)}
    notes = sample.notes("select")
    too_few = _too_few({"select": sample})
    estimate = t_interval(sample.values) if len(sample.values) else None
    if too_few:
        return CheckResult(
            description,
            "inconclusive",
            _with_notes(too_few, notes),
            seeds,
            primary,
            estimate=estimate,
            without_value=sample.without_value,
            not_run=_not_run(data, [check.select]),
        )
    # Oriented so that larger is the claim's way: value - bound for at_least, bound - value for at_most.
    differences = sample.values - bound if check.at_least is not None else bound - sample.values
    holds, fails = _one_sample(differences, 0.0)
    assert estimate is not None
    reason = f"mean {estimate.fmt()} (95% t interval); {holds.method}, one-sided p {_fmt_p(holds.p_value)}"
    return CheckResult(
        description,
        _verdict(holds.p_value, fails.p_value),
        _with_notes(reason, notes),
        seeds,
        primary,
        test=holds,
        p_holds=holds.p_value,
        p_fails=fails.p_value,
        effect=float(np.mean(differences)),
        spread=float(np.std(differences, ddof=1)),
        lean_holds=int(np.sum(differences > 0)),
        lean_fails=int(np.sum(differences < 0)),
        estimate=estimate,
        differences=differences,
        without_value=sample.without_value,
    )


def margin_in_units(check: CheckSpec, data: SuiteData, worse: np.ndarray) -> float:
    """The check's margin in the metric's units, as its `margin_scale` defines."""
    if check.margin_scale == "absolute" or check.margin == 0:
        return check.margin
    if check.margin_scale == "horizon":
        assert check.better is not None
        horizon = data.select(check.better).found[0].run.config.env.horizon
        return check.margin * horizon
    return check.margin * abs(float(np.mean(worse)))


def _comparison_description(check: CheckSpec) -> str:
    assert check.better is not None and check.worse is not None
    metric, worse_metric = check.metric, check.worse_metric or check.metric
    if check.relation == "ratio":
        word = f"at most {check.max_ratio:g} x" if check.max_ratio is not None else f"at least {check.min_ratio:g} x"
    else:
        word = "not worse than" if check.relation == "not_worse" else "better than"
    if worse_metric != metric:
        return (
            f"{metric.describe()} of [{_describe(check.better)}] {word} {worse_metric.describe()} of [{_describe(check.worse)}]"
        )
    return f"{metric.describe()}: [{_describe(check.better)}] {word} [{_describe(check.worse)}]"


def pair_by_seed(better: Sample, worse: Sample) -> tuple[np.ndarray, np.ndarray] | None:
    """The two sides aligned by seed when they have the same seeds, one value each; else None."""
    b_seeds, w_seeds = list(better.seeds), list(worse.seeds)
    if len(set(b_seeds)) != len(b_seeds) or set(b_seeds) != set(w_seeds) or len(w_seeds) != len(set(w_seeds)):
        return None
    order_b, order_w = np.argsort(better.seeds), np.argsort(worse.seeds)
    return better.values[order_b], worse.values[order_w]


def _oriented(check: CheckSpec, better: np.ndarray, worse: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(x, y, shift): the claim holds when x - y is above `shift` (larger is better). A ratio
    bound r becomes a difference: mean(better) <= r mean(worse) is r worse - better >= 0."""
    sign = 1.0 if higher_is_better(check.metric) else -1.0
    if check.relation == "ratio":
        ratio = check.max_ratio if check.max_ratio is not None else check.min_ratio
        assert ratio is not None
        return sign * better, sign * ratio * worse, 0.0
    return sign * better, sign * worse, (margin if check.relation == "better" else -margin)


def _survival_notes(better: Sample, worse: Sample) -> list[str]:
    """Restricted mean times to the level per side (Kaplan-Meier, up to the horizon)."""
    if better.horizon is None or worse.horizon is None:
        return []
    notes = []
    for side, sample in (("better", better), ("worse", worse)):
        reached = sample.values < sample.horizon
        rmst = restricted_mean(sample.values, reached, sample.horizon)
        notes.append(f"{side}: restricted mean {rmst.fmt(0)} up to {sample.horizon:g}, {int(np.sum(~reached))} censored")
    return notes


def _comparison(check: CheckSpec, data: SuiteData, primary: bool) -> CheckResult:
    assert check.better is not None and check.worse is not None
    better_sample = metric_sample(data.select(check.better), check.metric)
    worse_sample = metric_sample(data.select(check.worse), check.worse_metric or check.metric)
    if better_sample.horizon is not None and worse_sample.horizon is not None:
        common = min(better_sample.horizon, worse_sample.horizon)
        better_sample, worse_sample = better_sample.capped(common), worse_sample.capped(common)
    description = _comparison_description(check)
    seeds = {"better": len(better_sample.values), "worse": len(worse_sample.values)}
    notes = better_sample.notes("better") + worse_sample.notes("worse")
    without = better_sample.without_value + worse_sample.without_value
    too_few = _too_few({"better": better_sample, "worse": worse_sample})
    if too_few:
        return CheckResult(
            description,
            "inconclusive",
            _with_notes(too_few, notes),
            seeds,
            primary,
            comparison=True,
            without_value=without,
            not_run=_not_run(data, [check.better, check.worse]),
        )
    margin = margin_in_units(check, data, worse_sample.values)
    paired = pair_by_seed(better_sample, worse_sample)
    if paired is not None:
        b, w = paired
        x, y, shift = _oriented(check, b, w, margin)
        differences = x - y
        holds, fails = _one_sample(differences, shift)
        estimate = t_interval(b - w)
        beyond = differences - shift
        lean_holds, lean_fails = int(np.sum(beyond > 0)), int(np.sum(beyond < 0))
        spread = float(np.std(differences, ddof=1))
    else:
        b, w = better_sample.values, worse_sample.values
        x, y, shift = _oriented(check, b, w, margin)
        holds = unpaired_permutation(x, y, "greater", shift=shift)
        fails = unpaired_permutation(x, y, "less", shift=shift)
        estimate = welch_interval(b, w)
        differences, lean_holds, lean_fails = np.zeros(0), 0, 0
        spread = float(np.sqrt((np.var(x, ddof=1) + np.var(y, ddof=1)) / 2.0))
    effect = float(np.mean(x) - np.mean(y) - shift)
    words = "paired by seed" if paired is not None else "unpaired (the sides' seeds differ)"
    reason = f"difference better - worse {estimate.fmt(3)} (95% t interval, {words}); {holds.method}, one-sided p {_fmt_p(holds.p_value)}"
    if check.relation == "ratio":
        reason = f"ratio of means {float(np.mean(b) / np.mean(w)):.3g}; " + reason
    if shift:
        reason += f"; margin {abs(shift):.3g}"
    if paired is not None:
        reason += f"; {lean_holds} of {len(differences)} seeds lean holds, {lean_fails} lean fails"
    notes += _survival_notes(better_sample, worse_sample)
    return CheckResult(
        description,
        _verdict(holds.p_value, fails.p_value),
        _with_notes(reason, notes),
        seeds,
        primary,
        comparison=True,
        paired=paired is not None,
        test=holds,
        p_holds=holds.p_value,
        p_fails=fails.p_value,
        effect=effect,
        spread=spread,
        lean_holds=lean_holds,
        lean_fails=lean_fails,
        estimate=estimate,
        differences=differences - shift if len(differences) else differences,
        without_value=without,
    )


def evaluate_check(check: CheckSpec, data: SuiteData, primary: bool = True) -> CheckResult:
    if check.select is not None:
        return _threshold(check, data, primary)
    return _comparison(check, data, primary)


def primary_p_values(checks: list[CheckResult]) -> tuple[float, float]:
    """(p holds, p fails) of a primary endpoint of one or more checks: it holds when every
    check does (intersection-union: the largest p), and fails when any check does (the
    smallest p, times the number of checks: Bonferroni)."""
    holds = max(_nan_to_one(c.p_holds) for c in checks)
    fails = min(1.0, len(checks) * min(_nan_to_one(c.p_fails) for c in checks))
    return holds, fails


def evaluate_claim(claim: ClaimSpec, data: SuiteData) -> ClaimResult:
    """The claim's verdict on its own (a family of one: `reachbench.reports.families` adjusts it).
    A claim with runs missing does not hold, whatever its checks say: the burden of proof is
    the claim's, and a run goes missing by crashing or running out of time, so the runs left
    are no random sample of the protocol's seeds. A fail is reported with its missing runs named."""
    primary = set(claim.primary_checks())
    checks = [evaluate_check(check, data, k in primary) for k, check in enumerate(claim.checks)]
    missing = sorted(
        {
            f"{run.run_id} ({run.title}, seed {run.config.seed})"
            for check in claim.checks
            for selection in check.selections().values()
            for run in data.select(selection).missing
        }
    )
    p_holds, p_fails = primary_p_values([checks[k] for k in sorted(primary)])
    result = ClaimResult(claim, "inconclusive", checks, missing, p_holds, p_fails)
    return decide(result, p_holds, p_fails, family_size=1, seeds_needed=0)


def decide(
    result: ClaimResult, adjusted_holds: float, adjusted_fails: float, family_size: int, seeds_needed: int | None
) -> ClaimResult:
    """The result with its adjusted p-values and the verdict they give."""
    verdict: Verdict = "inconclusive"
    if adjusted_fails <= ALPHA:
        verdict = "fails"
    elif adjusted_holds <= ALPHA and not result.missing_runs:
        verdict = "holds"
    return ClaimResult(
        result.claim,
        verdict,
        result.checks,
        result.missing_runs,
        result.p_holds,
        result.p_fails,
        adjusted_holds,
        adjusted_fails,
        family_size,
        seeds_needed if verdict == "inconclusive" else 0,
        result.seeds_cap,
    )
