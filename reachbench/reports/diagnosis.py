"""Why a claim does not hold: which of the things a replication can tell apart it is.

- `incomplete`: runs are missing, so the verdict waits for them (a claim with runs missing
  never holds, see `evaluate_claim`);
- `too_short`: runs too short for a metric's window have no value, so a side has fewer than
  two seeds: longer runs would settle it, not more seeds;
- `not_powered`: the estimate leans one way but the seeds cannot decide it at the family's
  level; the power analysis says about how many seeds per side would (at most the cap);
- `unpowered`: not powered within the cap: even the cap's seeds would not give the power;
- `undecidable`: the estimate leans neither way (the sides are equal on every seed, or sit
  on the bound): no number of seeds decides it as designed, another experiment would;
- `setup_difference`: the claim fails and its suite names differences from the paper's
  setup that could change its outcome (`ClaimSpec.setup_differences`);
- `not_reproduced`: the claim fails with no such difference named. Its label speaks of the
  paper's result only for the paper's results; a proposal of the paper's or a claim of the
  project's own "does not show".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from reachbench.reports.claims import MIN_SEEDS, ClaimResult

Category = Literal["incomplete", "too_short", "not_powered", "unpowered", "undecidable", "setup_difference", "not_reproduced"]

LABELS: dict[Category, str] = {
    "incomplete": "runs missing",
    "too_short": "runs too short to tell",
    "not_powered": "not powered at these seeds",
    "unpowered": "not powered within the cap",
    "undecidable": "undecidable as designed",
    "setup_difference": "a difference of setup",
    "not_reproduced": "the paper's result does not reproduce",
}


@dataclass(frozen=True)
class Diagnosis:
    category: Category
    text: str
    seeds_needed: int | None = None  # per side, for not_powered
    family: str = "paper"  # the claim's family: only the paper's results "reproduce" or not

    @property
    def label(self) -> str:
        if self.category == "not_reproduced" and self.family == "proposals":
            return "the paper's proposal does not show"
        if self.category == "not_reproduced" and self.family != "paper":
            return "the claimed result does not show"
        return LABELS[self.category]


def _setup(result: ClaimResult) -> str:
    return "; ".join(result.claim.setup_differences)


def lean_text(result: ClaimResult) -> str:
    """`4 of 5 seeds lean fails`, or the direction alone for an unpaired endpoint."""
    check = result.deciding_check()
    if result.lean == "neither":
        return "leans neither way"
    count = check.lean_fails if result.lean == "fails" else check.lean_holds
    seeds = check.lean_holds + check.lean_fails
    if seeds:
        total = max(check.seeds.values())
        return f"leans {result.lean}: {count} of {total} seeds"
    return f"leans {result.lean}"


def diagnose(result: ClaimResult) -> Diagnosis | None:
    """The diagnosis of a claim that fails or is inconclusive; None when it holds."""
    if result.verdict == "holds":
        return None
    family = result.claim.family_name
    if result.verdict == "fails":
        failing = "; ".join(c.description for c in result.primary if c.lean == "fails")
        waiting = f" ({len(result.missing_runs)} run(s) still missing)" if result.missing_runs else ""
        if result.claim.setup_differences:
            return Diagnosis(
                "setup_difference", f"fails ({failing}){waiting} where the setup differs from the paper's: {_setup(result)}"
            )
        return Diagnosis(
            "not_reproduced", f"fails ({failing}){waiting} with no difference of setup known to explain it", family=family
        )
    if result.missing_runs:
        so_far = "; the primary endpoint holds on the runs there are" if result.adjusted_p_holds <= 0.05 else ""
        return Diagnosis("incomplete", f"{len(result.missing_runs)} run(s) missing; the verdict waits for them{so_far}")
    short = [c for c in result.primary if min(c.seeds.values(), default=0) < MIN_SEEDS]
    if short:
        if any(c.without_value for c in short):
            return Diagnosis(
                "too_short",
                f"fewer than {MIN_SEEDS} seeds on a side have a value: runs too short for the "
                "metric's window, or logs that predate the metric",
            )
        if any(c.not_run for c in short):
            return Diagnosis(
                "unpowered",
                "not run in this profile: it leaves out the runs of a side (the suite file's comment on the profile says why)",
            )
        return Diagnosis(
            "unpowered",
            f"fewer than {MIN_SEEDS} seeds on a side: the suite (or its profile) runs too few seeds to test it at all",
        )
    lean = lean_text(result)
    if result.lean == "neither":
        return Diagnosis(
            "undecidable",
            f"{lean}: the primary endpoint's estimate sits on its bound, so no number of "
            "seeds decides it; an endpoint with headroom would",
        )
    if result.seeds_needed is None:
        return Diagnosis(
            "unpowered",
            f"{lean}, adjusted p {result.p_value:.3g}: more than {result.seeds_cap} seeds per "
            "side would be needed for 80% power at the family's level",
        )
    return Diagnosis(
        "not_powered",
        f"{lean}, adjusted p {result.p_value:.3g}: about {result.seeds_needed} seeds per side "
        "would decide it (80% power at the family's Holm level, the pilot's effect and spread)",
        result.seeds_needed,
    )
