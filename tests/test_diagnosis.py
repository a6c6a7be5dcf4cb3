"""Why a claim does not hold (reachbench.reports.diagnosis), the "Does it replicate?" table and
the log manifest: on hand-built results for each category, and on synthetic logs of the
paper's own suite files."""

import csv
import dataclasses
import hashlib
from pathlib import Path

import pytest

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.reports.claims import CheckResult, ClaimResult, evaluate_claim
from reachbench.reports.data import SuiteData
from reachbench.reports.diagnosis import diagnose, lean_text
from reachbench.reports.families import adjust_families
from reachbench.reports.inference import seeds_for_power
from reachbench.reports.replication import README_END, README_START, update_readme
from reachbench.reports.report import build_report
from reachbench.reports.report_spec import ClaimSpec, load_declarations
from reachbench.reports.sections import claim_notes
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import evaluation, write_log, write_suite_logs
from tests.test_claims_paper import PAPER, c4_make, claim_on, shifted
from tests.test_reference_report import unresolved


def _check(verdict, effect=0.1, seeds=5, without_value=0, lean=(5, 0), paired=True):
    """A paired check whose per-seed differences lean `lean` = (holds, fails) seeds."""
    p_holds, p_fails = {"holds": (1 / 32, 1.0), "fails": (1.0, 1 / 32)}.get(verdict, (0.2, 0.8))
    return CheckResult(
        "a check",
        verdict,
        "the reason",
        {"better": seeds, "worse": seeds},
        comparison=True,
        paired=paired,
        p_holds=p_holds,
        p_fails=p_fails,
        effect=effect,
        spread=0.2,
        lean_holds=lean[0] if paired else 0,
        lean_fails=lean[1] if paired else 0,
        without_value=without_value,
    )


def _claim(verdict, checks, setup=(), missing=(), claim_id="X1", caveats=(), seeds_needed=0, family=None):
    spec = ClaimSpec(
        id=claim_id,
        section="t",
        text="t",
        family=family,
        setup_differences=list(setup),
        caveats=list(caveats),
        checks=[{"metric": "final_eval_success", "select": {"seed": 0}, "at_least": 0.9}] * len(checks),
    )
    p_holds, p_fails = checks[0].p_holds, checks[0].p_fails
    return ClaimResult(spec, verdict, checks, list(missing), p_holds, p_fails, p_holds, p_fails, 1, seeds_needed)


@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_a_claims_caveats_are_printed_whatever_its_verdict(verdict):
    notes = claim_notes(
        _claim(
            verdict, [_check(verdict, effect=0.1 if verdict == "holds" else -0.1)], caveats=["the setup tilts it", "so does this"]
        )
    )
    assert "caveats: the setup tilts it; so does this" in notes
    # A caveat is no setup difference: it never becomes the reason a claim fails.
    assert not any(n.startswith("why not holds: a difference of setup") for n in notes)
    plain = claim_notes(_claim(verdict, [_check(verdict, effect=0.1 if verdict == "holds" else -0.1)]))
    # Every claim states its endpoint's numbers; one that does not hold says why.
    assert plain[0].startswith(
        "primary endpoint (project family of 1): one-sided p 0.0312 for holds"
        if verdict == "holds"
        else "primary endpoint (project family of 1): one-sided p 1 for holds, 0.0312 for fails"
    )
    assert plain == [n for n in notes if not n.startswith("caveats")]
    assert any(n.startswith("why not holds") for n in plain) == (verdict == "fails")


@pytest.mark.parametrize(
    ("claim", "category", "seeds"),
    [
        (_claim("holds", [_check("holds")]), None, None),
        # Missing runs come first for an open claim, whatever else it lacks.
        (_claim("inconclusive", [_check("inconclusive")], missing=["abc (t, seed 1)"], seeds_needed=9), "incomplete", None),
        (_claim("inconclusive", [_check("inconclusive", seeds=1)], missing=["abc (t, seed 1)"]), "incomplete", None),
        # One seed with a value because the others' runs are too short for the window: longer runs.
        (_claim("inconclusive", [_check("inconclusive", seeds=1, without_value=4)]), "too_short", None),
        # One seed because the profile runs one: no test at all.
        (_claim("inconclusive", [_check("inconclusive", seeds=1)]), "unpowered", None),
        (_claim("fails", [_check("fails", effect=-0.1, lean=(0, 5)), _check("holds")]), "not_reproduced", None),
        # A fail stands with runs missing (it names them, see below).
        (_claim("fails", [_check("fails", effect=-0.1, lean=(0, 5))], missing=["abc (t, seed 1)"]), "not_reproduced", None),
        (_claim("fails", [_check("fails", effect=-0.1, lean=(0, 5))], setup=["50-step episodes"]), "setup_difference", None),
        # Leaning one way, decidable within the cap: how many seeds per side would decide it.
        (_claim("inconclusive", [_check("inconclusive", lean=(4, 1))], seeds_needed=9), "not_powered", 9),
        (_claim("inconclusive", [_check("inconclusive", effect=-0.1, lean=(1, 4))], seeds_needed=14), "not_powered", 14),
        # Leaning one way, but the cap's seeds would not give the power.
        (_claim("inconclusive", [_check("inconclusive", lean=(3, 2))], seeds_needed=None), "unpowered", None),
        # Equal on every seed: no number of seeds decides it.
        (_claim("inconclusive", [_check("inconclusive", effect=0.0, lean=(0, 0))], seeds_needed=None), "undecidable", None),
    ],
)
def test_each_way_a_claim_can_fall_short_gets_its_own_diagnosis(claim, category, seeds):
    diagnosis = diagnose(claim)
    assert (diagnosis.category if diagnosis else None) == category
    assert (diagnosis.seeds_needed if diagnosis else None) == seeds
    if category == "setup_difference":
        assert "50-step episodes" in diagnosis.text
    if category == "not_powered":
        assert f"about {seeds} seeds per side would decide it" in diagnosis.text
    if category == "not_reproduced" and claim.missing_runs:
        assert "(1 run(s) still missing)" in diagnosis.text
    if category == "unpowered" and claim.seeds_needed is None:
        assert "more than 20 seeds per side would be needed" in diagnosis.text


def test_the_lean_counts_seeds_where_the_test_is_paired_and_names_the_direction_alone_where_not():
    assert lean_text(_claim("inconclusive", [_check("inconclusive", lean=(4, 1))])) == "leans holds: 4 of 5 seeds"
    assert lean_text(_claim("inconclusive", [_check("inconclusive", effect=-0.1, lean=(1, 4))])) == "leans fails: 4 of 5 seeds"
    assert lean_text(_claim("inconclusive", [_check("inconclusive", paired=False)])) == "leans holds"
    assert lean_text(_claim("inconclusive", [_check("inconclusive", effect=0.0, lean=(0, 0))])) == "leans neither way"
    # One primary check leaning fails makes the claim lean fails, whatever the others do.
    mixed = _claim("inconclusive", [_check("inconclusive"), _check("inconclusive", effect=-0.1, lean=(2, 3))])
    assert mixed.lean == "fails" and mixed.deciding_check() is mixed.checks[1]
    assert lean_text(mixed) == "leans fails: 3 of 5 seeds"


@pytest.mark.parametrize(
    ("claim_id", "family", "label"),
    [
        ("C12", None, "the paper's result does not reproduce"),
        ("A1", "proposals", "the paper's proposal does not show"),  # the paper never ran its proposals
        ("C11b", None, "the claimed result does not show"),  # a suffixed id is one of the project's readings
        ("S1", None, "the claimed result does not show"),
        ("X1", None, "the claimed result does not show"),
    ],
)
def test_only_the_papers_results_are_said_not_to_reproduce(claim_id, family, label):
    failing = diagnose(_claim("fails", [_check("fails", effect=-0.1, lean=(0, 5))], claim_id=claim_id, family=family))
    assert failing.category == "not_reproduced" and failing.label == label
    assert "with no difference of setup known to explain it" in failing.text


@pytest.mark.slow
def test_an_estimate_that_leans_holds_says_how_many_seeds_would_decide_it(tmp_path):
    # TD3 + HER 4 of 5 seeds within 2/3 of DDPG + HER's steps, one well outside: p 0.125.
    result = adjust_families(
        [claim_on(tmp_path, "fig2", "C4", c4_make([1000, 5000, 3000, 2000, 4000], shifted(6000, spread=2)))]
    )[0]
    check = result.checks[0]
    assert result.verdict == "inconclusive" and result.p_holds == pytest.approx(4 / 32)
    assert (check.lean_holds, check.lean_fails) == (4, 1)
    # The power analysis takes the pilot's effect and spread as the truth, at the family's level.
    expected = seeds_for_power(check.effect, check.spread, 0.05)
    assert result.seeds_needed == expected and 5 < expected <= 20
    diagnosis = diagnose(result)
    assert diagnosis.category == "not_powered" and diagnosis.seeds_needed == expected
    assert diagnosis.text.startswith(f"leans holds: 4 of 5 seeds, adjusted p 0.125: about {expected} seeds per side")


@pytest.mark.slow
def test_a_fail_is_a_setup_difference_only_where_the_suite_names_one(tmp_path):
    # C4 names the hyperparameters the paper leaves out: TD3 + HER faster, but not by a third, on every seed.
    c4 = claim_on(tmp_path, "fig2", "C4", c4_make(shifted(5000), shifted(6000)))
    assert c4.verdict == "fails" and c4.claim.setup_differences
    diagnosis = diagnose(c4)
    assert diagnosis.category == "setup_difference" and diagnosis.label == "a difference of setup"
    assert all(difference in diagnosis.text for difference in c4.claim.setup_differences)

    # The same fail of a claim that names no difference is not reproduced.
    bare = dataclasses.replace(c4, claim=c4.claim.model_copy(update={"setup_differences": []}))
    assert diagnose(bare).category == "not_reproduced" and diagnose(bare).label == "the paper's result does not reproduce"
    assert diagnose(bare).text.startswith("fails (steps_to_success(>= 0.9): [label=td3-her] at most 0.6667 x [label=ddpg-her])")


def _fig3_logs(results: Path, dense_success: float, missing_seed: int | None = None, missing_reward: str | None = None):
    """fig3's runs, without seed `missing_seed` (only of reward `missing_reward`, if given)."""
    suite = load_suite(PAPER / "fig3.yaml")

    def make(run):
        if run.config.seed == missing_seed and missing_reward in (None, run.config.env.reward):
            return None
        success = dense_success if run.config.env.reward == "dense" else 0.1
        return [], [evaluation(s, s // 100, success) for s in range(0, 30001, 1000)]

    write_suite_logs(suite, results, make)
    return suite


@pytest.mark.slow
def test_the_report_writes_the_claims_table_into_the_readme_and_a_manifest_of_every_log(tmp_path):
    results, out = tmp_path / "results", tmp_path / "repo" / "reports" / "paper"
    suite = _fig3_logs(results, dense_success=0.95, missing_seed=4, missing_reward="sparse")  # the sparse side's fifth
    readme = tmp_path / "repo" / "README.md"
    readme.parent.mkdir(parents=True)
    readme.write_text(f"# title\n\n{README_START}\nold table\n{README_END}\n\nrest\n")
    # One log records its wall time, as a real run's does (rewritten with the same curve).
    timed = next(r.config for r in suite.runs if r.config.env.reward == "dense")
    write_log(
        results,
        timed,
        [],
        [evaluation(s, s // 100, 0.95) for s in range(0, 30001, 1000)],
        summary={"wall_seconds": 612.5},
        provenance={"cpu": {"model": "Some CPU", "torch_capability": "AVX512"}},
    )
    build_report([suite], ResultStore(results), out, link_logs=False, readme=readme)

    text = readme.read_text()
    assert "old table" not in text and text.startswith("# title\n") and text.endswith("rest\n")
    row = next(line for line in text.splitlines() if line.startswith("| **C5**"))
    # The sides' seeds differ (sparse misses seed 4), so the test is unpaired: 5 vs 4, and its
    # lean has a direction but no seed count.
    assert "| 5 vs 4 |" in row
    assert "**inconclusive** (leans holds; runs missing: 1)" in row  # it cannot hold, and says why
    assert "| difference 0.90 [0.90, 0.90] |" in row  # 0.95 of 10 goals is 1.0, against 0.1
    # The exact permutation test of 5 against 4 seeds: 1 of C(9, 4) = 126 splits.
    assert f"| {1 / 126:.3g} (holds; family of 1) |" in row
    assert "[fig3-success](reports/paper/figures/fig3-success.png)" in row
    assert (readme.parent / "reports/paper/figures/fig3-success.png").is_file()
    assert "Evidence: exploratory: pilot, seeds 0-4. The paper's results: 0 holds, 0 fails, 1 inconclusive (of 1)." in text
    index = (out / "index.md").read_text()
    assert "## Does it replicate?" in index and "[fig3-success](figures/fig3-success.png)" in index
    assert ".mcap" not in index  # no link to a log the report is kept without
    assert unresolved(out / "index.md") == [] and unresolved(readme) == []
    page = (out / "index.html").read_text()
    assert "<h2>Does it replicate?</h2>" in page and "href='#fig-fig3-success'" in page and "id='fig-fig3-success'" in page
    assert ".mcap" not in page

    with open(out / "data" / "logs.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == len(suite.runs) == 10
    store = ResultStore(results)
    missing = [row for row in rows if row["status"] == "missing"]
    assert [(row["seed"], row["sha256"]) for row in missing] == [("4", "")]
    for row in rows:
        if row["status"] != "missing":
            log = store.log(row["run_id"])
            assert row["status"] == "done" and row["suites"] == "fig3"
            assert row["sha256"] == hashlib.sha256(log.read_bytes()).hexdigest()
            assert int(row["bytes"]) == log.stat().st_size
            assert row["wall_seconds"] == ("612.5" if row["run_id"] == timed.run_id else "")
            assert row["cpu"] == ("Some CPU" if row["run_id"] == timed.run_id else "")
    assert "Run time: 0.2 h summed over the 1 logs that record it" in index
    assert "CPUs in the run logs: Some CPU (1 runs), not recorded (8 runs);" in index


@pytest.mark.slow
def test_the_table_reports_a_claim_that_cannot_be_decided_with_its_diagnosis(tmp_path):
    results, out = tmp_path / "results", tmp_path / "out"
    suite = _fig3_logs(results, dense_success=0.1)  # dense no better than sparse: every pair ties
    build_report([suite], ResultStore(results), out)
    index = (out / "index.md").read_text()
    row = next(line for line in index.splitlines() if line.startswith("| **C5**"))
    assert (
        "| **inconclusive** (leans neither way; undecidable as designed) | difference 0.00 [0.00, 0.00] "
        "| 1 (holds; family of 1) | 5 pairs |"
    ) in row
    assert (
        "why not holds: undecidable as designed: leans neither way: the primary endpoint's estimate sits on its "
        "bound, so no number of seeds decides it"
    ) in index
    assert "primary endpoint (paper family of 1): one-sided p 1 for holds, 1 for fails" in index
    assert ".mcap)" in index  # by default the logs are linked
    # The per-seed differences plot: every seed at 0.
    assert (out / "figures" / "claim-C5-differences.png").stat().st_size > 1000


def test_a_readme_without_the_markers_is_refused_with_what_it_needs(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(ReachbenchError, match=r"README.md: needs the lines <!-- replication-table:start --> and"):
        update_readme(readme, "| table |")
    with pytest.raises(ReachbenchError, match=r"cannot read it"):
        update_readme(tmp_path / "absent.md", "| table |")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("dense_success", "missing_seed", "verdict", "category"),
    [
        (0.95, None, "holds", None),
        # The primary endpoint holds on the runs there are, but a hold must rest on all of them.
        (0.95, 4, "inconclusive", "incomplete"),
        # A fail stands with runs missing, and names them.
        (0.02, None, "fails", "failed"),
        (0.02, 4, "fails", "failed"),
    ],
)
def test_a_claim_with_runs_missing_never_holds_but_may_fail(tmp_path, dense_success, missing_seed, verdict, category):
    suite = _fig3_logs(tmp_path / "results", dense_success, missing_seed=missing_seed, missing_reward="sparse")
    claim = next(c for c in load_declarations(suite).claims if c.id == "C5")
    result = evaluate_claim(claim, SuiteData(suite, ResultStore(tmp_path / "results")))
    assert result.verdict == verdict and len(result.missing_runs) == (missing_seed is not None)
    # The check's own verdict ignores missing runs: with seed 4 missing it still holds.
    assert result.checks[0].verdict == ("holds" if dense_success > 0.1 else "fails")
    # Complete, the sides pair by seed (1/32); with one missing they do not (1/126).
    assert result.checks[0].paired == (missing_seed is None)
    assert min(result.p_holds, result.p_fails) == pytest.approx(1 / 32 if missing_seed is None else 1 / 126)
    diagnosis = diagnose(result)
    if category == "failed":  # either way of failing, as the suite declares C5
        category = "setup_difference" if claim.setup_differences else "not_reproduced"
    assert (diagnosis.category if diagnosis else None) == category
    if category == "incomplete":
        assert diagnosis.text == "1 run(s) missing; the verdict waits for them; the primary endpoint holds on the runs there are"
    if verdict == "fails" and missing_seed is not None:
        assert "(1 run(s) still missing)" in diagnosis.text


def _fig3_profile_logs(results: Path, profile: str, dense_success: float):
    """fig3's runs of `profile`: 200 episodes, dense at `dense_success`, sparse at 0.1."""
    suite = load_suite(PAPER / "fig3.yaml", profile)

    def make(run):
        success = dense_success if run.config.env.reward == "dense" else 0.1
        return [], [evaluation(s, s // 100, success) for s in range(0, 20001, 1000)]

    write_suite_logs(suite, results, make)
    return suite


@pytest.mark.slow
def test_the_pilots_verdicts_stand_beside_the_confirmatory_ones(tmp_path, capsys):
    from reachbench.cli.main import main

    confirm, pilot, out = tmp_path / "confirm", tmp_path / "pilot", tmp_path / "out"
    _fig3_profile_logs(confirm, "confirm", dense_success=0.95)  # 11 seeds: dense beats sparse on each
    _fig3_profile_logs(pilot, "paper", dense_success=0.1)  # 5 seeds: every pair ties
    readme = tmp_path / "README.md"
    readme.write_text(f"{README_START}\n{README_END}\n")
    argv = ["report", str(PAPER / "fig3.yaml"), "--profile", "confirm", "--results", str(confirm), "--out", str(out)]
    assert main([*argv, "--pilot", "paper", "--pilot-results", str(pilot), "--readme", str(readme), "--no-pictures"]) == 0
    for page in (out / "index.md", readme):
        lines = page.read_text().splitlines()
        header = next(line for line in lines if line.startswith("| claim |"))
        assert header.endswith("| seeds | pilot (exploratory) | figure |")
        row = next(line for line in lines if line.startswith("| **C5**"))
        # Confirmed: 11 of 11 pairs lean holds, the exact sign-flip floor 2^-11; the pilot beside it.
        assert f"| **holds** | difference 0.90 [0.90, 0.90] | {2**-11:.3g} (holds; family of 1) | 11 pairs |" in row
        assert "| inconclusive (leans neither way); p 1; 5 pairs |" in row
        assert (
            "Evidence: confirmatory: the pre-registered confirm profile, on fresh seeds. The paper's results: 1 holds, "
            "0 fails, 0 inconclusive (of 1)." in page.read_text()
        )
        assert (
            "Beside each verdict, the pilot's (exploratory: profile paper, seeds 0-4, 10 of its 10 runs, listed in "
            "data/pilot-logs.csv), evaluated the same way on its own runs. Pilot: The paper's results: 0 holds, 0 fails, "
            "1 inconclusive (of 1)."
        ) in page.read_text()
    assert "pilot (exploratory)" in (out / "index.html").read_text()
    # Each side's logs in a manifest of its own: the confirmation's 22, the pilot's 10.
    with open(out / "data" / "logs.csv", newline="") as stream:
        assert {row["seed"] for row in csv.DictReader(stream)} == {str(s) for s in range(5, 16)}
    with open(out / "data" / "pilot-logs.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 10 and all(row["status"] == "done" for row in rows)

    # Without --pilot the table has no pilot column; --fresh drops what an earlier report left.
    (out / "figures" / "stale.png").write_bytes(b"old")
    assert main([*argv, "--no-pictures"]) == 0
    assert "pilot (exploratory)" not in (out / "index.md").read_text() and (out / "figures" / "stale.png").exists()
    assert main([*argv, "--no-pictures", "--fresh"]) == 0
    assert not (out / "figures" / "stale.png").exists() and not (out / "data" / "pilot-logs.csv").exists()
    assert (out / "figures" / "fig3-success.png").exists() and (out / "data" / "logs.csv").exists()
    # A pilot of the rendered profile is refused, and so are pilot results without a pilot.
    assert main([*argv, "--pilot", "confirm", "--no-pictures"]) == 2
    assert main([*argv, "--pilot-results", str(pilot), "--no-pictures"]) == 2
    err = capsys.readouterr().err
    assert "--pilot confirm: names the profile the report renders; a pilot is another one" in err
    assert "--pilot-results needs --pilot, the profile the pilot ran" in err


@pytest.mark.slow
def test_a_claim_whose_rows_the_profile_leaves_out_says_it_is_not_run(tmp_path):
    from tests.test_claims_paper import c7_make

    # fig4's confirm profile runs reach-next only: C7's other side is not run, not missing.
    c7 = claim_on(tmp_path, "fig4", "C7", c7_make(False, True), profile="confirm")
    assert c7.missing_runs == [] and c7.verdict == "inconclusive"
    assert [c.not_run for c in c7.primary] == [9, 9]  # reach-stop (then reach-break), seeds 5-13
    diagnosis = diagnose(c7)
    assert diagnosis.category == "unpowered" and diagnosis.label == "not powered within the cap"
    assert diagnosis.text.startswith("not run in this profile: it leaves out the runs of a side")
    # The same claim with a side that merely has too few seeds keeps the general reason.
    c6 = claim_on(tmp_path, "fig4", "C6", c7_make(False, True), profile="confirm", seeds=[5])
    assert all(c.not_run == 0 for c in c6.primary) and diagnose(c6).text.startswith("fewer than 2 seeds on a side")
