"""Evaluating a paper claim against the runs: holds, fails or inconclusive, with intervals.

Each check draws its bootstrap resamples from a generator seeded by its claim id and
index alone, so a verdict is the same whichever other suites a report renders, and in
whatever order.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from harness.reports.data import LoadedRun, Selected, SuiteData
from harness.reports.metrics import MetricSpec, compute_metric, higher_is_better, is_censored
from harness.reports.spec import CheckSpec, ClaimSpec
from harness.reports.stats import (
    Interval,
    difference_ci,
    effective_seeds,
    mean_interval,
    probability_of_improvement_ci,
    ratio_ci,
    seeded_rng,
    seeds_to_settle,
)

Verdict = Literal["holds", "fails", "inconclusive"]
MIN_SEEDS = 2


@dataclass(frozen=True)
class Sample:
    """A metric over a selection: one value per seed that has one."""

    values: np.ndarray
    censored: int = 0  # values that are a bound, not a measurement (never reached the level)
    without_value: int = 0  # runs (or seeds, for a sweep metric) whose log gives no value

    def notes(self, side: str) -> list[str]:
        notes = [f"{side}: {self.censored} of {len(self.values)} censored"] if self.censored else []
        if self.without_value:
            notes.append(f"{side}: {self.without_value} without a value (too short, or a log that predates the metric)")
        return notes


@dataclass(frozen=True)
class CheckResult:
    description: str
    verdict: Verdict
    reason: str
    seeds: dict[str, int]
    probability_of_improvement: Interval | None = None
    difference: Interval | None = None
    mean: Interval | None = None
    ratio: Interval | None = None
    comparison: bool = False
    #: Of an inconclusive check whose interval spans its bound: the seeds per side at which
    #: an interval as wide per 1/sqrt(seeds) would settle it (inf: the estimate sits on the
    #: bound). None: settled, or not a matter of seeds (too few seeds, censored values).
    settle_seeds: float | None = None
    without_value: int = 0  # runs (or seeds) of its selections whose logs give the metric no value


@dataclass(frozen=True)
class ClaimResult:
    claim: ClaimSpec
    verdict: Verdict
    checks: list[CheckResult]
    missing_runs: list[str] = field(default_factory=list)


def check_rng(claim_id: str, index: int) -> np.random.Generator:
    return seeded_rng(f"claim/{claim_id}/{index}")


def _per_run_sample(runs: list[LoadedRun], metric: MetricSpec) -> Sample:
    pairs = [(compute_metric(r.data, metric), is_censored(r.data, metric)) for r in runs if r.data is not None]
    kept = [(v, c) for v, c in pairs if not np.isnan(v)]
    return Sample(
        values=np.array([v for v, _ in kept], dtype=float),
        censored=sum(1 for _, c in kept if c),
        without_value=len(pairs) - len(kept),
    )


def param_to_reach_sample(runs: list[LoadedRun], metric: MetricSpec) -> Sample:
    """Per seed, the smallest `params.<param>` among its runs whose `of` metric reaches
    `level`; a seed that never does is censored at twice the largest value tried."""
    assert metric.param is not None and metric.of is not None and metric.level is not None
    by_seed: dict[int, list[tuple[float, float]]] = defaultdict(list)
    for run in runs:
        if run.data is not None:
            value = compute_metric(run.data, metric.of)
            if not np.isnan(value):
                by_seed[run.run.config.seed].append((float(run.run.config.params[metric.param]), value))
    tried = [param for pairs in by_seed.values() for param, _ in pairs]
    ceiling = 2.0 * max(tried) if tried else float("nan")
    values, censored = [], 0
    for seed in sorted(by_seed):
        reaching = [param for param, value in by_seed[seed] if value >= metric.level]
        values.append(min(reaching) if reaching else ceiling)
        censored += 0 if reaching else 1
    seeds = {r.run.config.seed for r in runs if r.data is not None}
    return Sample(np.array(values, dtype=float), censored, without_value=len(seeds) - len(by_seed))


def metric_sample(selected: Selected, metric: MetricSpec) -> Sample:
    if metric.name == "param_to_reach":
        return param_to_reach_sample(selected.found, metric)
    return _per_run_sample(selected.found, metric)


def metric_values(selected: Selected, metric: MetricSpec) -> np.ndarray:
    return metric_sample(selected, metric).values


def _describe(selection: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in selection.items())


def _too_few(values: dict[str, np.ndarray]) -> str | None:
    short = [f"{name}: {len(v)} seed(s)" for name, v in values.items() if len(v) < MIN_SEEDS]
    return f"needs >= {MIN_SEEDS} seeds per side ({'; '.join(short)})" if short else None


def _with_notes(reason: str, notes: list[str]) -> str:
    return f"{reason} ({'; '.join(notes)})" if notes else reason


def _threshold(check: CheckSpec, data: SuiteData, rng: np.random.Generator) -> CheckResult:
    assert check.select is not None
    metric = check.metric
    sample = metric_sample(data.select(check.select), metric)
    values = sample.values
    bound = check.at_least if check.at_least is not None else check.at_most
    assert bound is not None
    relation = ">=" if check.at_least is not None else "<="
    description = f"{metric.describe()} of [{_describe(check.select)}] {relation} {bound:g}"
    seeds = {"select": len(values)}
    too_few = _too_few({"select": values})
    if too_few:
        mean = mean_interval(values, rng) if len(values) else None
        return CheckResult(description, "inconclusive", _with_notes(too_few, sample.notes("select")), seeds, mean=mean,
                           without_value=sample.without_value)
    mean = mean_interval(values, rng)
    if check.at_least is not None:
        verdict: Verdict = "holds" if mean.low >= bound else "fails" if mean.high < bound else "inconclusive"
    else:
        verdict = "holds" if mean.high <= bound else "fails" if mean.low > bound else "inconclusive"
    notes = sample.notes("select")
    # A censored value is a lower bound (see _respect_censoring): it can show a mean too low.
    if sample.censored and ((check.at_most is not None and verdict == "holds") or (check.at_least is not None and verdict == "fails")):
        verdict = "inconclusive"
        notes.append("no verdict that censored seeds could reverse: their true values are larger")
    reason = _with_notes(f"mean {mean.fmt()} (95% CI over seeds)", notes)
    settle = seeds_to_settle(mean, bound, len(values)) if verdict == "inconclusive" and not sample.censored else None
    return CheckResult(description, verdict, reason, seeds, mean=mean, settle_seeds=settle, without_value=sample.without_value)


def margin_in_units(check: CheckSpec, data: SuiteData, worse: np.ndarray) -> float:
    """The check's margin in the metric's units, as its `margin_scale` defines."""
    if check.margin_scale == "absolute" or check.margin == 0:
        return check.margin
    if check.margin_scale == "horizon":
        assert check.better is not None
        horizon = data.select(check.better).found[0].run.config.env.horizon
        return check.margin * horizon
    return check.margin * abs(float(np.mean(worse)))


def _ratio_verdict(check: CheckSpec, better: np.ndarray, worse: np.ndarray, rng: np.random.Generator) -> tuple[Verdict, str, Interval | None]:
    if (better <= 0).any() or (worse <= 0).any():
        return "inconclusive", "a ratio needs positive values on both sides", None
    ratio = ratio_ci(better, worse, rng)
    if check.max_ratio is not None:
        bound, word = check.max_ratio, "<="
        verdict: Verdict = "holds" if ratio.high <= bound else "fails" if ratio.low > bound else "inconclusive"
    else:
        assert check.min_ratio is not None
        bound, word = check.min_ratio, ">="
        verdict = "holds" if ratio.low >= bound else "fails" if ratio.high < bound else "inconclusive"
    return verdict, f"ratio of means {ratio.fmt(3)} (needs {word} {bound:g})", ratio


def _comparison_description(check: CheckSpec) -> str:
    assert check.better is not None and check.worse is not None
    metric, worse_metric = check.metric, check.worse_metric or check.metric
    if check.relation == "ratio":
        word = f"at most {check.max_ratio:g} x" if check.max_ratio is not None else f"at least {check.min_ratio:g} x"
    else:
        word = "not worse than" if check.relation == "not_worse" else "better than"
    if worse_metric != metric:
        return f"{metric.describe()} of [{_describe(check.better)}] {word} {worse_metric.describe()} of [{_describe(check.worse)}]"
    return f"{metric.describe()}: [{_describe(check.better)}] {word} [{_describe(check.worse)}]"


def _margin_verdict(check: CheckSpec, improvement: Interval, difference: Interval, margin: float) -> Verdict:
    """`better` and `not_worse` on the oriented difference (larger is better)."""
    if check.relation == "not_worse":
        return "holds" if difference.low >= -margin else "fails" if difference.high < -margin else "inconclusive"
    if improvement.low > 0.5 and difference.estimate > margin:
        return "holds"
    # A margin is part of the claim ("a great deal"): an improvement surely smaller fails it.
    if improvement.high < 0.5 or (margin > 0 and difference.high < margin):
        return "fails"
    return "inconclusive"


def _margin_settle(check: CheckSpec, improvement: Interval, difference: Interval, margin: float, seeds: float) -> float:
    """`seeds_to_settle` of an inconclusive `better` / `not_worse`, toward the verdict its
    estimates point to (see `_margin_verdict`)."""
    if check.relation == "not_worse":
        return seeds_to_settle(difference, -margin, seeds)
    if improvement.estimate > 0.5 and difference.estimate > margin:
        return seeds_to_settle(improvement, 0.5, seeds)  # a hold needs P(improvement) surely above 0.5
    toward_fail = []
    if improvement.estimate < 0.5:
        toward_fail.append(seeds_to_settle(improvement, 0.5, seeds))
    if margin > 0 and difference.estimate < margin:
        toward_fail.append(seeds_to_settle(difference, margin, seeds))
    return min(toward_fail, default=float("inf"))


def _comparison(check: CheckSpec, data: SuiteData, rng: np.random.Generator) -> CheckResult:
    assert check.better is not None and check.worse is not None
    better_sample = metric_sample(data.select(check.better), check.metric)
    worse_sample = metric_sample(data.select(check.worse), check.worse_metric or check.metric)
    better, worse = better_sample.values, worse_sample.values
    description = _comparison_description(check)
    seeds = {"better": len(better), "worse": len(worse)}
    notes = better_sample.notes("better") + worse_sample.notes("worse")
    too_few = _too_few({"better": better, "worse": worse})
    if too_few:
        return CheckResult(description, "inconclusive", _with_notes(too_few, notes), seeds, comparison=True,
                           without_value=better_sample.without_value + worse_sample.without_value)
    # Orient so that larger always means better, whatever the metric's direction.
    sign = 1.0 if higher_is_better(check.metric) else -1.0
    improvement = probability_of_improvement_ci(sign * better, sign * worse, rng)
    difference = difference_ci(sign * better, sign * worse, rng)
    reason = f"P(improvement) {improvement.fmt()}, oriented difference {difference.fmt(3)}"
    ratio, settle = None, None
    per_side = effective_seeds(len(better), len(worse))
    if check.relation == "ratio":
        verdict, ratio_reason, ratio = _ratio_verdict(check, better, worse, rng)
        reason = f"{ratio_reason}; {reason}"
        if verdict == "inconclusive" and ratio is not None:
            bound = check.max_ratio if check.max_ratio is not None else check.min_ratio
            assert bound is not None
            settle = seeds_to_settle(ratio, bound, per_side)
    else:
        margin = margin_in_units(check, data, worse)
        if check.margin_scale != "absolute" and check.margin:
            reason += f", margin {check.margin:g} x {check.margin_scale} = {margin:.3g}"
        verdict = _margin_verdict(check, improvement, difference, margin)
        if verdict == "inconclusive":
            settle = _margin_settle(check, improvement, difference, margin, per_side)
    verdict, caveat = _respect_censoring(verdict, better_sample.censored, worse_sample.censored)
    if better_sample.censored or worse_sample.censored:
        settle = None  # censored values (bounds), not only the interval's width, keep it open
    notes += caveat
    return CheckResult(
        description, verdict, _with_notes(reason, notes), seeds, improvement, difference, ratio=ratio, comparison=True,
        settle_seeds=settle, without_value=better_sample.without_value + worse_sample.without_value,
    )


def _respect_censoring(verdict: Verdict, better_censored: int, worse_censored: int) -> tuple[Verdict, list[str]]:
    """A censored value (a run that never reached the level) is a lower bound of a
    lower-is-better metric: its true value is larger. So a censored `worse` side can only
    look better than it is (a fail is not shown), and a censored `better` side too (a hold
    is not shown); either verdict becomes inconclusive."""
    if verdict == "fails" and worse_censored:
        return "inconclusive", ["no fail while the worse side has censored seeds: their true values are larger"]
    if verdict == "holds" and better_censored:
        return "inconclusive", ["no hold while the better side has censored seeds: their true values are larger"]
    return verdict, []


def evaluate_check(check: CheckSpec, data: SuiteData, rng: np.random.Generator) -> CheckResult:
    if check.select is not None:
        return _threshold(check, data, rng)
    return _comparison(check, data, rng)


def evaluate_claim(claim: ClaimSpec, data: SuiteData) -> ClaimResult:
    """Every check must hold for the claim to hold, and one that fails makes it fail. A claim
    with runs missing does not hold, whatever its checks say: the burden of proof is the
    claim's, and a run goes missing by crashing or running out of time, so the runs left are
    no random sample of the protocol's seeds. A fail is reported with its missing runs named."""
    checks = [evaluate_check(check, data, check_rng(claim.id, k)) for k, check in enumerate(claim.checks)]
    verdicts = {c.verdict for c in checks}
    missing = sorted(
        {
            f"{run.run_id} ({run.title}, seed {run.config.seed})"
            for check in claim.checks
            for selection in check.selections().values()
            for run in data.select(selection).missing
        }
    )
    verdict: Verdict = "fails" if "fails" in verdicts else "holds" if verdicts == {"holds"} and not missing else "inconclusive"
    return ClaimResult(claim, verdict, checks, missing)
