"""The pre-registered confirmation: every reference suite's `confirm` profile runs fresh seeds
only, and each primary endpoint on enough seeds, paired where it compares, that its exact test
can decide it at its family's Holm level."""

from collections import Counter
from pathlib import Path

import pytest

from reachbench.core.suite import load_suite, matches
from reachbench.reports.claims import ALPHA
from reachbench.reports.inference import minimum_p
from reachbench.reports.report_spec import load_declarations

ROOT = Path(__file__).resolve().parent.parent
SUITES = sorted((ROOT / "suites" / "paper").glob("*.yaml")) + [ROOT / "suites" / "baselines.yaml"]
#: Claims the confirm profile leaves untested, as their suite files say: the pilot asks for
#: more seeds than the cap (or no number of seeds decides it), so the rows only they read are
#: not run.
NOT_RUN = {"C7", "C11b", "V1", "B3"}
#: Comparisons whose sides run other seeds, as the suite file says: C3 asks for more than the
#: cap and takes the seeds its rows run for C2 (11) and C4 (9).
UNPAIRED = {"C3"}


def _claims(profile: str) -> list[tuple]:
    """(suite, claim) for every claim of the reference suites under `profile`."""
    found = []
    for path in SUITES:
        suite = load_suite(path, profile)
        found += [(suite, claim) for claim in load_declarations(suite).claims]
    return found


@pytest.mark.parametrize("path", SUITES, ids=lambda p: p.stem)
def test_the_confirmation_runs_fresh_seeds_only(path):
    pilot, confirm = load_suite(path, "paper"), load_suite(path, "confirm")
    pilot_seeds, confirm_seeds = {r.config.seed for r in pilot.runs}, {r.config.seed for r in confirm.runs}
    assert confirm_seeds and min(confirm_seeds) >= 5 and pilot_seeds.isdisjoint(confirm_seeds)
    assert not {r.run_id for r in pilot.runs} & {r.run_id for r in confirm.runs}


def test_every_primary_endpoint_can_be_decided_at_its_familys_level():
    claims = _claims("confirm")
    sizes = Counter(claim.family_name for _, claim in claims)
    assert sizes == {"paper": 14, "proposals": 3, "project": 11}
    problems = []
    for suite, claim in claims:
        if claim.id in NOT_RUN:
            continue
        level = ALPHA / sizes[claim.family_name]
        for index in claim.primary_checks():
            check = claim.checks[index]
            seeds = {
                side: {r.config.seed for r in suite.runs if matches(r.selectors(), selection)}
                for side, selection in check.selections().items()
            }
            if "better" in seeds and seeds["better"] != seeds["worse"] and claim.id not in UNPAIRED:
                problems.append(f"{claim.id} check {index}: sides on other seeds, so unpaired: {seeds}")
            n = min(len(s) for s in seeds.values())
            paired = len({frozenset(s) for s in seeds.values()}) == 1
            if minimum_p(n, paired) > level:
                problems.append(f"{claim.id} check {index}: {n} seeds give p >= {minimum_p(n):.3g} > {level:.3g}")
    assert problems == []


def test_the_checks_floor_catches_a_profile_with_too_few_seeds():
    # 8 seeds cannot decide a claim of the paper's 14 results at Holm's first step; 9 can.
    assert minimum_p(8) > ALPHA / 14 >= minimum_p(9)
    assert minimum_p(5) > ALPHA / 3 >= minimum_p(6) and minimum_p(7) > ALPHA / 11 >= minimum_p(8)
