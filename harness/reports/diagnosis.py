"""Why a claim does not hold: which of the things a replication can tell apart it is.

- `incomplete`: runs are missing, so the verdict waits for them (a claim with runs missing
  never holds, see `evaluate_claim`);
- `too_few_seeds`: an interval spans the claim's bound; about how many seeds per side would
  settle it follows from the interval's width (`CheckResult.settle_seeds`);
- `too_short`: seeds that never reached the level within the budget keep it open (their
  true values are bounds), or runs too short for a metric's window have no value: longer
  runs would settle it, not more seeds;
- `setup_difference`: the claim fails and its suite names differences from the paper's
  setup that could change its outcome (`ClaimSpec.setup_differences`);
- `not_reproduced`: the claim fails with no such difference named, or the two sides are so
  alike that no practical number of seeds would tell them apart. Its label speaks of the
  paper's result only for the paper's claims; a claim of the project's own "does not show".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from harness.reports.claims import MIN_SEEDS, ClaimResult

Category = Literal["incomplete", "too_few_seeds", "too_short", "setup_difference", "not_reproduced"]

#: Beyond this many seeds per side a difference is too small to matter at this scale.
PRACTICAL_SEEDS = 100

LABELS: dict[Category, str] = {
    "incomplete": "runs missing",
    "too_few_seeds": "too few seeds to tell",
    "too_short": "runs too short to tell",
    "setup_difference": "a difference of setup",
    "not_reproduced": "the paper's result does not reproduce",
}


@dataclass(frozen=True)
class Diagnosis:
    category: Category
    text: str
    seeds_to_settle: int | None = None  # per side, for too_few_seeds
    of_paper: bool = True  # a claim of the paper's, not one of the project's own

    @property
    def label(self) -> str:
        if self.category == "not_reproduced" and not self.of_paper:
            return "the claimed result does not show"
        return LABELS[self.category]


def _setup(result: ClaimResult) -> str:
    return "; ".join(result.claim.setup_differences)


def diagnose(result: ClaimResult) -> Diagnosis | None:
    """The diagnosis of a claim that fails or is inconclusive; None when it holds. A failing
    check decides first (every check must hold, so the claim cannot hold whatever the rest
    show), then missing runs, then sides with too few seeds, then the open checks."""
    if result.verdict == "holds":
        return None
    if result.verdict == "fails":
        failing = "; ".join(c.description for c in result.checks if c.verdict == "fails")
        waiting = f" ({len(result.missing_runs)} run(s) still missing)" if result.missing_runs else ""
        if result.claim.setup_differences:
            return Diagnosis("setup_difference", f"fails ({failing}){waiting} where the setup differs from the paper's: {_setup(result)}")
        return Diagnosis("not_reproduced", f"fails ({failing}){waiting} with no difference of setup known to explain it",
                         of_paper=result.claim.is_paper)
    if result.missing_runs:
        so_far = "; every check holds on the runs there are" if all(c.verdict == "holds" for c in result.checks) else ""
        return Diagnosis("incomplete", f"{len(result.missing_runs)} run(s) missing; the verdict waits for them{so_far}")
    short = [c for c in result.checks if min(c.seeds.values(), default=0) < MIN_SEEDS]
    if any(c.without_value for c in short):
        return Diagnosis("too_short", f"fewer than {MIN_SEEDS} seeds on a side have a value: runs too short for the "
                         "metric's window, or logs that predate the metric")
    if short:
        return Diagnosis("too_few_seeds", f"fewer than {MIN_SEEDS} seeds on a side: the suite (or its profile) runs too "
                         "few seeds to test it at all")
    open_checks = [c for c in result.checks if c.verdict == "inconclusive"]
    if any(c.settle_seeds is None for c in open_checks):
        return Diagnosis("too_short", "seeds that never reached the level within the budget keep it open: "
                         "longer runs, not more seeds, would settle it")
    needed = max(c.settle_seeds or math.inf for c in open_checks)
    if needed > PRACTICAL_SEEDS:
        effect = "the effect the paper reports" if result.claim.is_paper else "the effect the claim states"
        return Diagnosis("not_reproduced", f"the estimate sits at the bound: more than {PRACTICAL_SEEDS} seeds per side "
                         f"would be needed to settle it, so {effect} is not visible here", of_paper=result.claim.is_paper)
    seeds = int(needed)
    return Diagnosis("too_few_seeds", f"about {seeds} seeds per side would settle it (from the width of its interval)", seeds)
