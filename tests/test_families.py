"""Claims in families (reachbench.reports.families): Holm's correction within each family and
never across, missing runs, the seeds a power analysis asks for, the family-wise error rate
on a null simulation, and verdicts that draw nothing at random."""

import numpy as np
import pytest

from reachbench.core.suite import load_suite
from reachbench.reports import inference
from reachbench.reports.claims import ALPHA, CheckResult, ClaimResult, evaluate_claim, primary_p_values
from reachbench.reports.data import SuiteData
from reachbench.reports.diagnosis import diagnose
from reachbench.reports.families import adjust_families, check_seeds_needed
from reachbench.reports.inference import paired_sign_flip, seeds_for_power
from reachbench.reports.report_spec import ClaimSpec, load_declarations
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import write_suite_logs
from tests.test_claims_paper import PAPER, c4_make, claim_on, shifted

THRESHOLD = [{"metric": "final_eval_success", "select": {"seed": 0}, "at_least": 0.9}]


def spec(claim_id, family=None, checks=1):
    return ClaimSpec(id=claim_id, section="t", text="t", family=family, checks=THRESHOLD * checks)


def check(p_holds=1.0, p_fails=1.0, effect=0.1, spread=0.2, paired=True):
    return CheckResult(
        "a check",
        "inconclusive",
        "",
        {"better": 5, "worse": 5},
        comparison=True,
        paired=paired,
        p_holds=p_holds,
        p_fails=p_fails,
        effect=effect,
        spread=spread,
    )


def claim(claim_id, p_holds=1.0, p_fails=1.0, family=None, missing=(), **check_fields):
    """A claim of one check with these p-values, on its own (as `evaluate_claim` gives it)."""
    checks = [check(p_holds, p_fails, **check_fields)]
    return ClaimResult(spec(claim_id, family), "inconclusive", checks, list(missing), *primary_p_values(checks))


def by_id(results):
    return {r.claim.id: r for r in results}


def test_holm_runs_within_each_family_and_never_across():
    results = adjust_families(
        [
            claim("C1", p_holds=0.01),
            claim("X1", p_holds=0.04),
            claim("C2", p_holds=0.02),
            claim("C3", p_holds=0.04),
            claim("X2", p_holds=0.03),
            claim("A1", p_holds=0.04, family="proposals"),
        ]
    )
    # In the order given, each with its family's size.
    assert [r.claim.id for r in results] == ["C1", "X1", "C2", "C3", "X2", "A1"]
    got = by_id(results)
    assert {i: r.family_size for i, r in got.items()} == {"C1": 3, "C2": 3, "C3": 3, "X1": 2, "X2": 2, "A1": 1}
    # The paper's: 0.01 x 3 = 0.03, 0.02 x 2 = 0.04, 0.04 x 1 = 0.04: all three hold. (Over all
    # six, C2 would need 0.02 x 5 = 0.10 and hold no more.)
    assert [got[i].adjusted_p_holds for i in ("C1", "C2", "C3")] == pytest.approx([0.03, 0.04, 0.04])
    assert [got[i].verdict for i in ("C1", "C2", "C3")] == ["holds"] * 3
    # The project's: 0.03 x 2 = 0.06, then max(0.06, 0.04 x 1): neither holds.
    assert [got[i].adjusted_p_holds for i in ("X1", "X2")] == pytest.approx([0.06, 0.06])
    assert [got[i].verdict for i in ("X1", "X2")] == ["inconclusive"] * 2
    # A proposal alone in its family keeps its own p.
    assert got["A1"].adjusted_p_holds == pytest.approx(0.04) and got["A1"].verdict == "holds"
    # The unadjusted p-values are kept beside the adjusted ones.
    assert [got[i].p_holds for i in ("C1", "X1")] == [0.01, 0.04]


def test_holm_adjusts_the_fails_direction_on_its_own():
    results = by_id(adjust_families([claim("C1", p_fails=0.01), claim("C2", p_fails=0.03), claim("C3", p_holds=0.001)]))
    # holds: 0.001 x 3; the others' 1 stays 1. fails: 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 1.
    assert [results[i].adjusted_p_holds for i in ("C1", "C2", "C3")] == pytest.approx([1.0, 1.0, 0.003])
    assert [results[i].adjusted_p_fails for i in ("C1", "C2", "C3")] == pytest.approx([0.03, 0.06, 1.0])
    assert [results[i].verdict for i in ("C1", "C2", "C3")] == ["fails", "inconclusive", "holds"]


def test_a_claim_with_missing_runs_never_holds_after_adjustment_but_may_fail():
    results = by_id(
        adjust_families(
            [
                claim("C1", p_holds=0.001, missing=["abc (t, seed 4)"]),
                claim("C2", p_fails=0.001, effect=-0.1, missing=["def (t, seed 4)"]),
                claim("C3", p_holds=0.001),
            ]
        )
    )
    assert results["C1"].adjusted_p_holds == pytest.approx(0.003) and results["C1"].verdict == "inconclusive"
    assert diagnose(results["C1"]).category == "incomplete"
    assert results["C2"].verdict == "fails"
    assert results["C3"].verdict == "holds"  # the same p without missing runs


def test_seeds_needed_is_filled_for_an_inconclusive_claim_and_zero_for_a_decided_one():
    results = by_id(
        adjust_families(
            [
                claim("C1", p_holds=0.2, effect=1.0, spread=1.0),  # leans holds
                claim("C2", p_fails=0.3, effect=-0.8, spread=0.6, paired=False),  # leans fails, unpaired
                claim("C3", p_holds=0.001),  # holds: needs no more seeds
                claim("C4", p_fails=0.4, effect=0.05, spread=5.0),  # 80% power would need far more than 20
                claim("C5", effect=0.0),  # leans neither way
            ]
        )
    )
    # 80% power at Holm's strictest level in a family of five, 0.05 / 5, with the pilot's effect
    # and spread: 13 pairs for an effect of one spread; unpaired, 13 a side for 4/3 of one.
    level = ALPHA / 5
    assert results["C1"].seeds_needed == seeds_for_power(1.0, 1.0, level) == 13
    assert results["C2"].seeds_needed == seeds_for_power(0.8, 0.6, level, paired=False) == 13
    assert diagnose(results["C1"]).category == diagnose(results["C2"]).category == "not_powered"
    assert results["C3"].verdict == "holds" and results["C3"].seeds_needed == 0
    assert results["C4"].seeds_needed is None and diagnose(results["C4"]).category == "unpowered"
    assert results["C5"].seeds_needed is None and diagnose(results["C5"]).category == "undecidable"


def test_seeds_needed_respects_the_exact_tests_floor():
    # No spread at all: only the floor 2^-n <= level decides. Alone, 2^-5 = 0.031 <= 0.05;
    # in a family of three, 0.05 / 3 = 0.017 needs 2^-6.
    assert check_seeds_needed(check(effect=0.1, spread=0.0), ALPHA) == 5
    assert check_seeds_needed(check(effect=0.1, spread=0.0), ALPHA / 3) == 6
    assert check_seeds_needed(check(effect=0.0, spread=0.0), ALPHA) is None


@pytest.mark.slow
def test_an_inconclusive_claim_says_how_many_seeds_would_decide_it_on_real_logs(tmp_path):
    # TD3 + HER within 2/3 of DDPG + HER's steps on 4 of 5 seeds: p 4/32, leaning holds.
    result = adjust_families(
        [claim_on(tmp_path, "fig2", "C4", c4_make([1000, 5000, 3000, 2000, 4000], shifted(6000, spread=2)))]
    )[0]
    primary = result.checks[0]
    assert result.verdict == "inconclusive" and result.lean == "holds"
    assert result.seeds_needed == seeds_for_power(primary.effect, primary.spread, ALPHA) and 5 < result.seeds_needed <= 20
    decided = adjust_families([claim_on(tmp_path, "fig2", "C4", c4_make(shifted(3000), shifted(6000)))])[0]
    assert decided.verdict == "holds" and decided.seeds_needed == 0


def test_seeds_needed_to_fail_counts_the_bonferroni_over_primary_checks():
    # Two primary checks, each contradicted on all 5 seeds with no spread: p_fails = 2 x 1/32 =
    # 0.0625, inconclusive. Five seeds cannot decide it, so the power analysis must ask for six.
    checks = [check(p_fails=1 / 32, effect=-0.2, spread=0.0) for _ in range(2)]
    result = ClaimResult(spec("C3", checks=2), "inconclusive", checks, [], *primary_p_values(checks))
    adjusted = adjust_families([result])[0]
    assert adjusted.verdict == "inconclusive" and adjusted.p_fails == pytest.approx(2 / 32)
    assert adjusted.seeds_needed == 6


def null_family(rng, n_seeds, members=5):
    """A family of claims, each one paired check of two identical arms (`n_seeds` seeds of
    N(0, 1) each), tested as claims.py does: the exact sign-flip test of the per-seed
    differences, in the claim's direction (holds) and the opposite one (fails)."""
    results = []
    for k in range(members):
        differences = rng.normal(size=n_seeds) - rng.normal(size=n_seeds)
        holds, fails = paired_sign_flip(differences, "greater"), paired_sign_flip(differences, "less")
        verdict = "holds" if holds.p_value <= ALPHA else "fails" if fails.p_value <= ALPHA else "inconclusive"
        checks = [
            CheckResult(
                "null",
                verdict,
                "",
                {"better": n_seeds, "worse": n_seeds},
                comparison=True,
                paired=True,
                p_holds=holds.p_value,
                p_fails=fails.p_value,
                effect=float(np.mean(differences)),
                spread=float(np.std(differences, ddof=1)),
            )
        ]
        results.append(ClaimResult(spec(f"C{k + 1}"), "inconclusive", checks, [], *primary_p_values(checks)))
    return results


@pytest.mark.slow
def test_holm_keeps_the_family_wise_rate_of_false_holds_at_five_percent():
    # 1,000 families of 5 claims whose two arms do not differ. Eight seeds, so a claim can hold
    # after Holm (5 x 1/256 < 0.05). The power analysis (cap 2) is not under test here.
    rng = np.random.default_rng(20240601)
    trials = 1000
    any_adjusted, any_unadjusted, unadjusted = 0, 0, 0
    for _ in range(trials):
        family = null_family(rng, n_seeds=8)
        adjusted = adjust_families(family, cap=2)
        any_adjusted += any(r.verdict == "holds" for r in adjusted)
        holds = [r.checks[0].verdict == "holds" for r in family]
        any_unadjusted += any(holds)
        unadjusted += sum(holds)
    error = 3 * np.sqrt(ALPHA * (1 - ALPHA) / trials)  # three Monte-Carlo standard errors
    assert any_adjusted / trials <= ALPHA + error
    # Not vacuous: each exact test alone holds at about its level (the largest attainable p at
    # or below 0.05 is 12/256), and without Holm some claim of five does far more often.
    assert unadjusted / (5 * trials) == pytest.approx(12 / 256, abs=error / np.sqrt(5))
    assert any_unadjusted / trials > 0.15


def _fingerprint(result):
    return repr(
        (
            result.verdict,
            result.p_holds,
            result.p_fails,
            result.adjusted_p_holds,
            result.adjusted_p_fails,
            result.seeds_needed,
            [
                (c.verdict, c.reason, c.p_holds, c.p_fails, c.effect, c.spread, c.estimate, c.differences.tolist())
                for c in result.checks
            ],
        )
    )


@pytest.mark.slow
def test_a_verdict_is_the_same_whatever_the_random_seeds(tmp_path, monkeypatch):
    # The same logs evaluated 20 times, with numpy's global generator and the Monte-Carlo
    # generator the exact tests are handed seeded otherwise each time: nothing on the verdict
    # path draws a random number, so nothing changes.
    suite = load_suite(PAPER / "fig2.yaml")
    claim_spec = next(c for c in load_declarations(suite).claims if c.id == "C4")
    write_suite_logs(suite, tmp_path / "results", c4_make([1000, 5000, 3000, 2000, 4000], shifted(6000, spread=2)))
    seen = set()
    for k in range(20):
        np.random.seed(k)
        monkeypatch.setattr(inference, "MC_SEED", 1000 + k)
        result = evaluate_claim(claim_spec, SuiteData(suite, ResultStore(tmp_path / "results")))
        seen.add(_fingerprint(adjust_families([result, claim("C1", p_holds=0.01)])[0]))
    assert len(seen) == 1
    # Not vacuous: an open claim, with p-values and an interval the seeds could have moved.
    result = evaluate_claim(claim_spec, SuiteData(suite, ResultStore(tmp_path / "results")))
    assert result.verdict == "inconclusive" and 0.05 < result.p_holds < 1 and result.checks[0].estimate.low < 0
