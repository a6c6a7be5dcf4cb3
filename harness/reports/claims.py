"""Evaluating a paper claim against the runs: holds, fails or inconclusive, with intervals."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from harness.reports.data import Selected, SuiteData
from harness.reports.metrics import MetricSpec, compute_metric, higher_is_better
from harness.reports.spec import CheckSpec, ClaimSpec
from harness.reports.stats import Interval, difference_ci, mean_interval, probability_of_improvement_ci

Verdict = Literal["holds", "fails", "inconclusive"]
MIN_SEEDS = 2


@dataclass(frozen=True)
class CheckResult:
    description: str
    verdict: Verdict
    reason: str
    seeds: dict[str, int]
    probability_of_improvement: Interval | None = None
    difference: Interval | None = None
    mean: Interval | None = None


@dataclass(frozen=True)
class ClaimResult:
    claim: ClaimSpec
    verdict: Verdict
    checks: list[CheckResult]
    missing_runs: list[str] = field(default_factory=list)


def metric_values(selected: Selected, metric: MetricSpec) -> np.ndarray:
    values = np.array([compute_metric(r.data, metric) for r in selected.found if r.data is not None], dtype=float)
    return values[~np.isnan(values)]


def _describe(selection: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in selection.items())


def _too_few(values: dict[str, np.ndarray]) -> str | None:
    short = [f"{name}: {len(v)} seed(s)" for name, v in values.items() if len(v) < MIN_SEEDS]
    return f"needs >= {MIN_SEEDS} seeds per side ({'; '.join(short)})" if short else None


def evaluate_check(check: CheckSpec, data: SuiteData, rng: np.random.Generator) -> CheckResult:
    metric = check.metric
    if check.select is not None:
        values = metric_values(data.select(check.select), metric)
        bound = check.at_least if check.at_least is not None else check.at_most
        relation = ">=" if check.at_least is not None else "<="
        description = f"{metric.describe()} of [{_describe(check.select)}] {relation} {bound:g}"
        seeds = {"select": len(values)}
        too_few = _too_few({"select": values})
        if too_few:
            mean = mean_interval(values, rng) if len(values) else None
            return CheckResult(description, "inconclusive", too_few, seeds, mean=mean)
        mean = mean_interval(values, rng)
        if check.at_least is not None:
            verdict: Verdict = "holds" if mean.low >= bound else "fails" if mean.high < bound else "inconclusive"
        else:
            verdict = "holds" if mean.high <= bound else "fails" if mean.low > bound else "inconclusive"
        return CheckResult(description, verdict, f"mean {mean.fmt()} (95% CI over seeds)", seeds, mean=mean)

    assert check.better is not None and check.worse is not None
    worse_metric = check.worse_metric or metric
    better = metric_values(data.select(check.better), metric)
    worse = metric_values(data.select(check.worse), worse_metric)
    word = "not worse than" if check.relation == "not_worse" else "better than"
    description = f"{metric.describe()}: [{_describe(check.better)}] {word} [{_describe(check.worse)}]"
    if worse_metric != metric:
        description = f"{metric.describe()} of [{_describe(check.better)}] {word} {worse_metric.describe()} of [{_describe(check.worse)}]"
    seeds = {"better": len(better), "worse": len(worse)}
    too_few = _too_few({"better": better, "worse": worse})
    if too_few:
        return CheckResult(description, "inconclusive", too_few, seeds)
    # Orient so that larger always means better, whatever the metric's direction.
    sign = 1.0 if higher_is_better(metric) else -1.0
    improvement = probability_of_improvement_ci(sign * better, sign * worse, rng)
    difference = difference_ci(sign * better, sign * worse, rng)
    if check.relation == "better":
        if improvement.low > 0.5 and difference.estimate > check.margin:
            verdict = "holds"
        elif improvement.high < 0.5:
            verdict = "fails"
        else:
            verdict = "inconclusive"
    else:
        verdict = "holds" if difference.low >= -check.margin else "fails" if difference.high < -check.margin else "inconclusive"
    reason = f"P(improvement) {improvement.fmt()}, oriented difference {difference.fmt(3)}"
    return CheckResult(description, verdict, reason, seeds, improvement, difference)


def evaluate_claim(claim: ClaimSpec, data: SuiteData, rng: np.random.Generator) -> ClaimResult:
    checks = [evaluate_check(check, data, rng) for check in claim.checks]
    verdicts = {c.verdict for c in checks}
    verdict: Verdict = "fails" if "fails" in verdicts else "holds" if verdicts == {"holds"} else "inconclusive"
    missing = sorted(
        {
            f"{run.run_id} ({run.title}, seed {run.config.seed})"
            for check in claim.checks
            for selection in check.selections().values()
            for run in data.select(selection).missing
        }
    )
    return ClaimResult(claim, verdict, checks, missing)
