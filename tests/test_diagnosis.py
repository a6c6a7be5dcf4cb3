"""Why a claim does not hold (harness.reports.diagnosis), the "Does it replicate?" table and
the log manifest: on synthetic logs of the paper's own suite files, in each direction."""

import csv
import hashlib
import math
from pathlib import Path

import pytest

from harness.errors import ReachbenchError
from harness.reports.claims import CheckResult, ClaimResult, _margin_settle, evaluate_claim
from harness.reports.data import SuiteData
from harness.reports.diagnosis import diagnose
from harness.reports.replication import README_END, README_START, update_readme
from harness.reports.report import build_report
from harness.reports.sections import claim_notes
from harness.reports.spec import CheckSpec, ClaimSpec, load_declarations
from harness.reports.stats import Interval, effective_seeds, seeds_to_settle
from harness.reports.synthetic import evaluation, write_log, write_suite_logs
from harness.store import ResultStore
from harness.suite import load_suite
from tests.test_claims_paper import PAPER, claim_on, jitter, reaching_90_at
from tests.test_reference_report import unresolved


def test_seeds_to_settle_scales_the_interval_as_one_over_root_seeds():
    # Estimate 0.8 below a bound of 0.85; the interval reaches 0.15 up: 5 * (0.15 / 0.05)^2 = 45.
    assert seeds_to_settle(Interval(0.8, 0.7, 0.95), 0.85, 5) == 45
    # Above the bound, the reach downward counts: 4 * (0.3 / 0.1)^2 = 36.
    assert seeds_to_settle(Interval(0.6, 0.3, 0.65), 0.5, 4) == 36
    assert seeds_to_settle(Interval(0.5, 0.2, 0.8), 0.5, 5) == math.inf
    assert seeds_to_settle(Interval(0.9, 0.88, 0.95), 0.5, 5) == 5  # settled already
    assert seeds_to_settle(Interval(0.8, 0.699, 0.95), 0.7, 5) == 6  # never fewer than one more seed
    assert seeds_to_settle(Interval(0.6, 0.3, 0.65), 0.5, 3.75) == 34  # 33.75, up
    assert seeds_to_settle(Interval(0.8, 0.699, 0.95), 0.7, 3.75) == 4


def test_unequal_sides_count_as_their_harmonic_mean():
    assert effective_seeds(5, 5) == 5 and effective_seeds(5, 3) == 3.75 and effective_seeds(3, 5) == 3.75


def _check(verdict, settle=None, seeds=5, without_value=0):
    return CheckResult("a check", verdict, "mean 0.5 [0.2, 0.8] (95% CI over seeds)", {"select": seeds}, settle_seeds=settle,
                       without_value=without_value)


def _claim(verdict, checks, setup=(), missing=(), claim_id="X1", caveats=()):
    spec = ClaimSpec(id=claim_id, section="t", text="t", checks=[{"metric": "final_eval_success", "select": {"seed": 0}, "at_least": 0.9}],
                     setup_differences=list(setup), caveats=list(caveats))
    return ClaimResult(spec, verdict, checks, list(missing))


@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_a_claims_caveats_are_printed_whatever_its_verdict(verdict):
    notes = claim_notes(_claim(verdict, [_check(verdict)], caveats=["the setup tilts it", "so does this"]))
    assert "caveats: the setup tilts it; so does this" in notes
    # A caveat is no setup difference: it never becomes the reason a claim fails.
    assert not any(n.startswith("why not holds: a difference of setup") for n in notes)
    assert claim_notes(_claim(verdict, [_check(verdict)])) == ([] if verdict == "holds" else [n for n in notes if n.startswith("why")])


@pytest.mark.parametrize(("claim", "category", "seeds"), [
    (_claim("holds", [_check("holds")]), None, None),
    (_claim("inconclusive", [_check("inconclusive", 12.0)], missing=["abc (t, seed 1)"]), "incomplete", None),
    (_claim("inconclusive", [_check("inconclusive", seeds=1)], missing=["abc (t, seed 1)"]), "incomplete", None),
    (_claim("inconclusive", [_check("inconclusive", seeds=1, without_value=4)]), "too_short", None),
    (_claim("inconclusive", [_check("inconclusive", seeds=1)]), "too_few_seeds", None),  # a one-seed profile
    (_claim("fails", [_check("fails"), _check("holds")]), "not_reproduced", None),
    # A surely failing check decides, whatever the others lack: every check must hold.
    (_claim("fails", [_check("fails"), _check("inconclusive", seeds=1)], missing=["abc (t, seed 1)"]), "not_reproduced", None),
    (_claim("fails", [_check("fails")], setup=["50-step episodes"]), "setup_difference", None),
    (_claim("inconclusive", [_check("inconclusive", 12.0), _check("inconclusive", 30.0), _check("holds")]), "too_few_seeds", 30),
    (_claim("inconclusive", [_check("inconclusive", 12.0), _check("inconclusive", None)]), "too_short", None),
    (_claim("inconclusive", [_check("inconclusive", math.inf)]), "not_reproduced", None),
    (_claim("inconclusive", [_check("inconclusive", 500.0)]), "not_reproduced", None),
])
def test_each_way_a_claim_can_fall_short_gets_its_own_diagnosis(claim, category, seeds):
    diagnosis = diagnose(claim)
    assert (diagnosis.category if diagnosis else None) == category
    assert (diagnosis.seeds_to_settle if diagnosis else None) == seeds
    if category == "setup_difference":
        assert "50-step episodes" in diagnosis.text


@pytest.mark.parametrize(("claim_id", "label", "effect"), [
    ("C12", "the paper's result does not reproduce", "the effect the paper reports"),
    ("C11b", "the paper's result does not reproduce", "the effect the paper reports"),
    ("S1", "the claimed result does not show", "the effect the claim states"),
    ("X1", "the claimed result does not show", "the effect the claim states"),
])
def test_only_the_papers_claims_are_said_not_to_reproduce_the_paper(claim_id, label, effect):
    at_bound = diagnose(_claim("inconclusive", [_check("inconclusive", math.inf)], claim_id=claim_id))
    failing = diagnose(_claim("fails", [_check("fails")], claim_id=claim_id))
    assert at_bound.category == failing.category == "not_reproduced"
    assert at_bound.label == failing.label == label
    assert effect in at_bound.text


def _c4(tmp_path, td3_at, spread):
    def make(run):
        if run.label not in ("td3-her", "ddpg-her"):
            return None
        base = td3_at if run.label == "td3-her" else 6000
        return [], reaching_90_at(base + 1000 * round(jitter(run, spread)))

    return claim_on(tmp_path, "fig2", "C4", make)


def test_an_interval_across_the_bound_says_how_many_seeds_would_settle_it(tmp_path):
    # TD3 + HER at 3000 +- 2000 steps against DDPG + HER at 6000 +- 2000: the ratio's interval
    # spans the bound of 2/3.
    result = _c4(tmp_path, td3_at=3000, spread=2)
    check = result.checks[0]
    assert result.verdict == "inconclusive" and check.ratio is not None
    assert check.ratio.low < 0.6667 < check.ratio.high
    assert check.settle_seeds == seeds_to_settle(check.ratio, 0.6667, 5) > 5
    diagnosis = diagnose(result)
    assert diagnosis is not None and diagnosis.category == "too_few_seeds"
    assert diagnosis.seeds_to_settle == int(check.settle_seeds)


def test_seeds_to_settle_unequal_sides_starts_from_the_equal_sides_as_wide(tmp_path):
    # The same runs as above, but DDPG + HER's seeds 3 and 4 missing: 5 vs 3 seeds are as wide
    # as 3.75 per side, so scaling from 5 per side (the larger side) would ask too many.
    def make(run):
        if run.label == "ddpg-her" and run.config.seed >= 3:
            return None
        if run.label not in ("td3-her", "ddpg-her"):
            return None
        base = 3000 if run.label == "td3-her" else 6000
        return [], reaching_90_at(base + 1000 * round(jitter(run, 2)))

    check = claim_on(tmp_path, "fig2", "C4", make).checks[0]
    assert check.seeds == {"better": 5, "worse": 3} and check.ratio.low < 0.6667 < check.ratio.high
    assert check.settle_seeds == seeds_to_settle(check.ratio, 0.6667, 3.75)
    assert check.settle_seeds < seeds_to_settle(check.ratio, 0.6667, 5)


def test_a_fail_is_a_setup_difference_only_where_the_suite_names_one(tmp_path):
    c4 = _c4(tmp_path, td3_at=5000, spread=1)  # C4 names the hyperparameters the paper leaves out
    assert c4.verdict == "fails" and diagnose(c4).category == "setup_difference"
    assert "stable-baselines3's defaults" in diagnose(c4).text

    def c3_make(run):  # HER makes no difference under sparse reward: C3 fails, and names no difference
        if run.config.env.reward != "sparse":
            return None
        return [], [evaluation(s, s // 100, 0.1) for s in range(0, 30001, 1000)]

    c3 = claim_on(tmp_path, "fig2", "C3", c3_make)
    assert c3.verdict == "fails" and diagnose(c3).category == "not_reproduced"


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


def test_the_report_writes_the_claims_table_into_the_readme_and_a_manifest_of_every_log(tmp_path):
    results, out = tmp_path / "results", tmp_path / "repo" / "reports" / "paper"
    suite = _fig3_logs(results, dense_success=0.95, missing_seed=4, missing_reward="sparse")  # the sparse side's fifth
    readme = tmp_path / "repo" / "README.md"
    readme.parent.mkdir(parents=True)
    readme.write_text(f"# title\n\n{README_START}\nold table\n{README_END}\n\nrest\n")
    # One log records its wall time, as a real run's does (rewritten with the same curve).
    timed = next(r.config for r in suite.runs if r.config.env.reward == "dense")
    write_log(results, timed, [], [evaluation(s, s // 100, 0.95) for s in range(0, 30001, 1000)], summary={"wall_seconds": 612.5},
              provenance={"cpu": {"model": "Some CPU", "torch_capability": "AVX512"}})
    build_report([suite], ResultStore(results), out, link_logs=False, readme=readme)

    text = readme.read_text()
    assert "old table" not in text and text.startswith("# title\n") and text.endswith("rest\n")
    row = next(line for line in text.splitlines() if line.startswith("| **C5**"))
    assert "| 5 vs 4 |" in row  # the seeds of each side: sparse misses one...
    assert "**inconclusive** (runs missing: 1)" in row  # ...so it cannot hold, and says why
    assert "[fig3-success](reports/paper/figures/fig3-success.png)" in row
    assert (readme.parent / "reports/paper/figures/fig3-success.png").is_file()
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


def test_the_table_reports_a_claim_that_fails_with_its_diagnosis(tmp_path):
    results, out = tmp_path / "results", tmp_path / "out"
    suite = _fig3_logs(results, dense_success=0.1)  # dense no better than sparse: every pair ties
    build_report([suite], ResultStore(results), out)
    index = (out / "index.md").read_text()
    row = next(line for line in index.splitlines() if line.startswith("| **C5**"))
    assert "| **inconclusive** (the paper's result does not reproduce) | P(improvement) 0.50 [0.50, 0.50] | 5 vs 5 |" in row
    assert "why not holds: the paper's result does not reproduce: the estimate sits at the bound" in index
    assert "the estimate sits on the bound: no number of seeds settles it" in index
    assert ".mcap)" in index  # by default the logs are linked


def test_a_readme_without_the_markers_is_refused_with_what_it_needs(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(ReachbenchError, match=r"README.md: needs the lines <!-- replication-table:start --> and"):
        update_readme(readme, "| table |")
    with pytest.raises(ReachbenchError, match=r"cannot read it"):
        update_readme(tmp_path / "absent.md", "| table |")


def _comparison_spec(**extra):
    return CheckSpec.model_validate({"metric": "eval_success_auc", "better": {"seed": 0}, "worse": {"seed": 1}, **extra})


def test_an_open_comparison_settles_toward_the_verdict_its_estimates_point_to():
    better = _comparison_spec()
    # P(improvement) 0.7 [0.4, 0.9], difference above the margin: a hold needs P's low end
    # above 0.5: 5 * ((0.7 - 0.4) / 0.2)^2 = 11.25 -> 12.
    assert _margin_settle(better, Interval(0.7, 0.4, 0.9), Interval(0.1, -0.05, 0.2), 0.0, 5) == 12
    # P(improvement) 0.4 [0.1, 0.6]: a fail needs P's high end below 0.5: 5 * (0.2 / 0.1)^2 = 20.
    assert _margin_settle(better, Interval(0.4, 0.1, 0.6), Interval(-0.1, -0.3, 0.05), 0.0, 5) == 20
    # A margin of 0.2 with a difference of 0.1 [-0.1, 0.3]: no hold is in sight, a fail needs the
    # difference's high end below the margin: 5 * ((0.3 - 0.1) / 0.1)^2 = 20.
    assert _margin_settle(better, Interval(0.7, 0.4, 0.9), Interval(0.1, -0.1, 0.3), 0.2, 5) == 20
    not_worse = _comparison_spec(relation="not_worse", margin=0.1)
    # not_worse holds when the difference's low end is above -margin: 5 * (0.2 / 0.05)^2 = 80.
    assert _margin_settle(not_worse, Interval(0.5, 0.3, 0.9), Interval(-0.05, -0.25, 0.1), 0.1, 5) == 80


@pytest.mark.parametrize(("dense_success", "missing_seed", "verdict", "category"), [
    (0.95, None, "holds", None),
    # Every check holds on the runs there are, but a hold must rest on all of them.
    (0.95, 4, "inconclusive", "incomplete"),
    # A fail stands with runs missing, and names them.
    (0.02, None, "fails", "not_reproduced"),
    (0.02, 4, "fails", "not_reproduced"),
])
def test_a_claim_with_runs_missing_never_holds_but_may_fail(tmp_path, dense_success, missing_seed, verdict, category):
    suite = _fig3_logs(tmp_path / "results", dense_success, missing_seed=missing_seed, missing_reward="sparse")
    claim = next(c for c in load_declarations(suite).claims if c.id == "C5")
    result = evaluate_claim(claim, SuiteData(suite, ResultStore(tmp_path / "results")))
    assert result.verdict == verdict and len(result.missing_runs) == (missing_seed is not None)
    assert all(c.verdict == verdict for c in result.checks) or verdict == "inconclusive"
    diagnosis = diagnose(result)
    assert (diagnosis.category if diagnosis else None) == category
    if category == "incomplete":
        assert diagnosis.text == "1 run(s) missing; the verdict waits for them; every check holds on the runs there are"
    if verdict == "fails" and missing_seed is not None:
        assert "(1 run(s) still missing)" in diagnosis.text
