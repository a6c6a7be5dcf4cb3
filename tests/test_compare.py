"""`reachbench compare`: a rerun is consistent with the reference when its metrics are equivalent
over seeds, and a changed one is not; claims' verdicts are compared on both."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from reachbench.cli.main import main
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import SuiteRun, load_suite
from reachbench.reports.compare import compare, parse_margins
from reachbench.reports.inference import welch_equivalence
from reachbench.testing.synthetic_logs import episode, evaluation, write_log

SUITE = {
    "name": "cmp",
    "algorithms": [{"name": "oracle"}, {"name": "random"}],
    "env": {"reward": "dense", "horizon": 50},
    "seeds": [0, 1, 2, 3, 4],
    "budget": {"steps": 200},
    "evaluation": {"every": 100, "episodes": 100},
    "figures": [
        {
            "id": "succ",
            "title": "Success",
            "x": "steps",
            "y": "eval_success",
            "panels": [
                {
                    "curves": [
                        {"label": "oracle", "select": {"algorithm": "oracle"}},
                        {"label": "random", "select": {"algorithm": "random"}},
                    ]
                }
            ],
        }
    ],
    "claims": [
        {
            "id": "K1",
            "section": "t",
            "text": "oracle learns more than random",
            "figure": "succ",
            "checks": [{"metric": "eval_success_auc", "better": {"algorithm": "oracle"}, "worse": {"algorithm": "random"}}],
        }
    ],
}
BASE = {"oracle": 0.8, "random": 0.3}
# Per-seed deviations of the final success; a rerun elsewhere draws them in another order.
SPREAD = np.array([-0.06, -0.03, 0.0, 0.03, 0.06])


@pytest.fixture
def suite_path(tmp_path: Path) -> Path:
    path = tmp_path / "cmp.yaml"
    path.write_text(yaml.safe_dump(SUITE))
    return path


def write_logs(results: Path, suite_path: Path, level, only: str | None = None) -> None:
    """A synthetic log per run: the evaluation success climbs linearly to `level(run)`."""
    for run in load_suite(suite_path).runs:
        if only is not None and run.config.algorithm != only:
            continue
        final = float(np.clip(level(run), 0.0, 1.0))
        evaluations = [
            evaluation(step, step // 50, final * step / 200, mean_return=-50 + 40 * final, goals=100) for step in (0, 100, 200)
        ]
        episodes = [episode(i, "agent", -50 + 40 * final, i == 3) for i in range(4)]
        write_log(results, run.config, episodes, evaluations)


def reference_level(run: SuiteRun) -> float:
    return BASE[run.config.algorithm] + SPREAD[run.config.seed]


def rerun_level(run: SuiteRun) -> float:
    """The same distribution over seeds, each seed's value another's: no seed repeats."""
    return BASE[run.config.algorithm] + SPREAD[(run.config.seed + 2) % 5]


def compare_cli(capsys, a: Path, b: Path, suite_path: Path, *flags: str) -> tuple[int, str]:
    code = main(["compare", str(a), str(b), str(suite_path), *flags])
    return code, capsys.readouterr().out


def rows(out: str, metric: str) -> list[str]:
    return [line for line in out.splitlines() if f"  {metric}  " in line]


@pytest.mark.slow
def test_identical_copies_are_consistent_metric_by_metric_and_log_by_log(tmp_path, suite_path, capsys):
    write_logs(tmp_path / "a", suite_path, reference_level)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path)
    assert code == 0, out
    final = rows(out, "final_eval_success")
    assert len(final) == 2  # one per family: oracle and random
    for line in final:
        assert "5/5" in line and "consistent: identical: equal values for the 5 seed(s)" in line
    assert "run families: 2 with logs in both, 0 in A only, 0 in B only" in out
    assert "K1     cmp    holds         holds         10/10     same verdict" in out
    assert out.rstrip().endswith(
        "result: consistent (10 consistent, 0 inconsistent, 0 not comparable; 1 claim, every verdict the same)"
    )


@pytest.mark.slow
def test_a_rerun_with_other_values_from_the_same_distribution_is_consistent_not_identical(tmp_path, suite_path):
    write_logs(tmp_path / "a", suite_path, reference_level)
    write_logs(tmp_path / "b", suite_path, rerun_level)
    comparison = compare(tmp_path / "a", tmp_path / "b", [load_suite(suite_path)], {})
    final = [r for r in comparison.rows if r.metric.name == "final_eval_success"]
    assert [r.outcome for r in final] == ["consistent", "consistent"]
    assert all(r.test is not None and r.reason.startswith("within the margin") for r in final)
    # The same values in another order: the means agree, the interval is centred on 0.
    assert final[0].mean_a == pytest.approx(0.8) and final[0].mean_b == pytest.approx(0.8)
    assert final[0].test.estimate == pytest.approx(0.0, abs=1e-12)
    assert comparison.logs == {key: (0, 5) for key in comparison.logs}  # no log repeats bit for bit
    assert comparison.consistent


@pytest.mark.slow
def test_a_rerun_whose_success_curve_is_shifted_is_inconsistent_and_flips_the_claim(tmp_path, suite_path, capsys):
    write_logs(tmp_path / "a", suite_path, reference_level)
    # A rerun with a deliberately changed learner: the oracle ends 0.5 lower, under random.
    write_logs(tmp_path / "b", suite_path, lambda run: reference_level(run) - (0.5 if run.config.algorithm == "oracle" else 0.0))
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path)
    assert code == 1
    oracle, random = rows(out, "final_eval_success")
    assert "oracle mujoco/dense/random/h50" in oracle and "inconsistent: differs" in oracle
    assert "-0.5 [-0.5" in oracle  # B - A: exactly the shift, every seed moved by it
    assert "consistent: identical" in random
    assert "VERDICT DIFFERS" in out and "K1" in out
    # Final success, final reached, success AUC and training return moved; steps to 90% did
    # not (no oracle seed reaches 90% on either side: all censored at the same horizon).
    assert "inconsistent" not in rows(out, r"steps_to_success(>= 0.9)")[0]
    assert "result: INCONSISTENT: 4 metric(s) inconsistent; verdicts differ for K1" in out


@pytest.mark.slow
def test_a_log_that_records_another_config_is_left_out_and_fails_the_comparison(tmp_path, suite_path, capsys):
    write_logs(tmp_path / "a", suite_path, reference_level)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    suite = load_suite(suite_path)
    run = suite.runs[0]
    changed = run.config.model_copy(update={"params": {**run.config.params, "gain": 99.0}})
    assert changed.run_id != run.run_id
    moved = write_log(
        tmp_path / "b",
        changed,
        [episode(i, "agent", -10.0, True) for i in range(4)],
        [evaluation(s, s // 50, 1.0, goals=100) for s in (0, 100, 200)],
    )
    moved.replace(tmp_path / "b" / f"{run.run_id}.mcap")  # a rerun of another config, under this run's name
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path)
    assert code == 1
    assert f"problem: B: {tmp_path / 'b' / run.run_id}.mcap records another config (its run id is {changed.run_id})" in out
    # Left out: the family is compared on its other 4 seeds, which are copies.
    assert "5/4" in rows(out, "final_eval_success")[0]
    assert "1 log(s) left out" in out


@pytest.mark.slow
def test_claims_on_b_take_a_s_logs_for_the_runs_b_lacks(tmp_path, suite_path):
    write_logs(tmp_path / "a", suite_path, reference_level)
    write_logs(tmp_path / "b", suite_path, rerun_level, only="oracle")
    comparison = compare(tmp_path / "a", tmp_path / "b", [load_suite(suite_path)], {})
    (claim,) = comparison.claims
    assert (claim.from_b, claim.runs) == (5, 10)
    assert claim.on_a.verdict == claim.on_b.verdict == "holds"
    assert [f.title for f in comparison.only_a] == ["random mujoco/dense/random/h50"]
    assert comparison.consistent


@pytest.mark.slow
def test_a_margin_override_makes_a_small_shift_inconsistent(tmp_path, suite_path, capsys):
    write_logs(tmp_path / "a", suite_path, reference_level)
    write_logs(tmp_path / "b", suite_path, lambda run: rerun_level(run) - 0.02)
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path)
    assert code == 0, out  # 0.02 lower is well within the default 0.15
    # Its 90% interval, -0.02 +- 0.056, is not within +-0.03.
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path, "--margin", "final_eval_success=0.03")
    assert code == 1
    assert all("  0.03  " in line and "inconsistent" in line for line in rows(out, "final_eval_success"))
    assert all("consistent: within the margin" in line for line in rows(out, "eval_success_auc"))


@pytest.mark.slow
def test_relative_margins_scale_with_the_reference_mean(tmp_path, suite_path):
    write_logs(tmp_path / "a", suite_path, reference_level)
    write_logs(tmp_path / "b", suite_path, rerun_level)
    comparison = compare(tmp_path / "a", tmp_path / "b", [load_suite(suite_path)], {"final_return": 0.1})
    oracle_return = next(r for r in comparison.rows if r.metric.name == "final_return")
    # Training return -50 + 40 x 0.8 = -18 on average: a tenth of it is the margin.
    assert oracle_return.mean_a == pytest.approx(-18.0)
    assert oracle_return.test is not None and oracle_return.test.margin == pytest.approx(1.8)
    assert oracle_return.margin.describe(oracle_return.mean_a) == "1.8 (0.1|A|)"


@pytest.mark.parametrize(
    "text, message",
    [
        ("final_eval_success", "expected METRIC=VALUE"),
        ("success=0.1", "expected METRIC=VALUE, METRIC one of final_eval_success,"),
        ("final_eval_success=-1", "VALUE must be a positive number (the metric's units for final_eval_success)"),
        ("final_return=abc", "VALUE must be a positive number (a fraction of |mean of A| for final_return)"),
    ],
)
def test_a_bad_margin_is_a_one_line_error(text, message):
    with pytest.raises(ReachbenchError, match=message.replace("(", r"\(").replace(")", r"\)").replace("|", r"\|")):
        parse_margins([text])


def test_a_directory_that_is_not_there_is_a_one_line_error(tmp_path, suite_path, capsys):
    assert main(["compare", str(tmp_path / "nowhere"), str(tmp_path), str(suite_path)]) == 2
    assert capsys.readouterr().err == f"reachbench: error: compare: A {tmp_path / 'nowhere'}: not a directory of run logs\n"


@pytest.mark.slow
def test_nothing_in_common_is_not_a_pass(tmp_path, suite_path, capsys):
    write_logs(tmp_path / "a", suite_path, reference_level)
    (tmp_path / "b").mkdir()
    code, out = compare_cli(capsys, tmp_path / "a", tmp_path / "b", suite_path)
    assert code == 1
    assert "no run family has logs in both A and B: nothing to compare" in out
    assert "nothing comparable" in out


# --------------------------------------------------------------------------- the equivalence test


def test_welch_equivalence_is_two_one_sided_welch_tests_and_their_90_percent_interval():
    x = np.array([0.70, 0.74, 0.78, 0.80, 0.83])
    y = np.array([0.72, 0.79, 0.81, 0.85])
    d = y.mean() - x.mean()
    vx, vy = x.var(ddof=1) / len(x), y.var(ddof=1) / len(y)
    se = math.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx**2 / (len(x) - 1) + vy**2 / (len(y) - 1))  # Welch-Satterthwaite
    half = stats.t.ppf(0.95, df) * se
    for margin in (0.05, 0.15):
        result = welch_equivalence(x, y, margin)
        assert result.estimate == pytest.approx(d)
        assert (result.interval.low, result.interval.high) == pytest.approx((d - half, d + half))
        p_lower = stats.t.sf((d + margin) / se, df)
        p_upper = stats.t.cdf((d - margin) / se, df)
        assert result.p_value == pytest.approx(max(p_lower, p_upper))
        # p <= 5% exactly when the 90% interval lies within the margin.
        assert (result.p_value <= 0.05) == (-margin < d - half and d + half < margin)
    assert welch_equivalence(x, y, 0.05).p_value > 0.05  # d = 0.033, half = 0.057: crosses 0.05
    assert welch_equivalence(x, y, 0.15).p_value < 0.05


def test_welch_equivalence_of_constant_sides_and_of_a_single_seed():
    assert welch_equivalence([0.5, 0.5], [0.6, 0.6], 0.15).p_value == 0.0
    assert welch_equivalence([0.5, 0.5], [0.7, 0.7], 0.15).p_value == 1.0
    single = welch_equivalence([0.5], [0.5, 0.6], 0.15)
    assert math.isnan(single.p_value) and single.estimate == pytest.approx(0.05)
