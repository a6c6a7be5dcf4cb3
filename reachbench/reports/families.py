"""Claims in families: Holm's correction within each, and the seeds a decision would need.

The families (`reachbench.reports.report_spec.FAMILIES`) are the paper's results, its proposals and
the project's own claims. Within a family, each claim's primary endpoint contributes one
p-value per direction (holds, fails); Holm's step-down correction adjusts each direction
over the family's claims, so the chance that any claim of a family is wrongly called holds
(or wrongly fails) is at most the level. A report's family is the claims of that family in
the suites it renders.

For a claim left inconclusive, the power analysis asks how many seeds per side would give
80% power to decide it in the direction its estimate leans, at Holm's strictest level for
the family (level / family size, a bound that holds at every step of Holm's procedure),
with the pilot's effect and spread taken as the truth: a guide for the next experiment,
not a result.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from reachbench.reports.claims import ALPHA, CheckResult, ClaimResult, decide
from reachbench.reports.inference import holm, seeds_for_power

#: The most seeds per side a power analysis may ask for.
SEEDS_CAP = 20
POWER = 0.8


def check_seeds_needed(check: CheckResult, level: float, cap: int = SEEDS_CAP) -> int | None:
    """Seeds per side for `POWER` at `level` to decide `check` the way it leans, from its
    effect and spread; None when `cap` seeds are not enough (or it leans neither way)."""
    if check.lean == "neither" or np.isnan(check.spread):
        return None
    paired = check.paired or not check.comparison
    return seeds_for_power(abs(check.effect), check.spread, level, power=POWER, cap=cap, paired=paired)


def claim_seeds_needed(result: ClaimResult, level: float, cap: int = SEEDS_CAP) -> int | None:
    """For a claim leaning fails, the seeds to show its failing check fails; leaning holds,
    the seeds for every primary check to hold (the most any of them needs)."""
    if result.lean == "fails":
        # A fail of any of k primary checks is a Bonferroni union: each must reach level / k.
        return check_seeds_needed(result.deciding_check(), level / len(result.primary), cap)
    if result.lean == "neither":
        return None
    needed = [check_seeds_needed(c, level, cap) for c in result.primary]
    return None if any(n is None for n in needed) else max(n for n in needed if n is not None)


def adjust_families(results: list[ClaimResult], alpha: float = ALPHA, cap: int = SEEDS_CAP) -> list[ClaimResult]:
    """The results, in the same order, with Holm-adjusted p-values and verdicts within each
    family, and the seeds an inconclusive one would need."""
    families: dict[str, list[int]] = defaultdict(list)
    for index, result in enumerate(results):
        families[result.claim.family_name].append(index)
    adjusted = list(results)
    for members in families.values():
        holds = holm({str(i): results[i].p_holds for i in members})
        fails = holm({str(i): results[i].p_fails for i in members})
        level = alpha / len(members)
        for i in members:
            result = results[i]
            adjusted[i] = decide(result, holds[str(i)], fails[str(i)], len(members), claim_seeds_needed(result, level, cap))
    return adjusted
