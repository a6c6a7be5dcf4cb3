import base64
import dataclasses
import io
from pathlib import Path

import numpy as np
import pytest
import yaml

from reachbench.cli.main import main
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.execution.executors import LocalProcessExecutor
from reachbench.execution.suite_runner import run_suite
from reachbench.reports.data import SuiteData
from reachbench.reports.report_spec import load_declarations
from reachbench.reports.tables import summarize_figure
from reachbench.runlog.reader import read_run
from reachbench.store.results_dir import ResultStore

FIGURES = [
    {
        "id": "ret",
        "title": "Return",
        "x": "episodes",
        "y": "return",
        "smooth": 2,
        "panels": [
            {
                "title": "sparse",
                "curves": [
                    {"label": "oracle", "select": {"algorithm": "oracle", "env.reward": "sparse"}},
                    {"label": "random", "select": {"algorithm": "random", "env.reward": "sparse"}},
                ],
            },
            {"title": "dense", "curves": [{"label": "oracle", "select": {"algorithm": "oracle", "env.reward": "dense"}}]},
        ],
    },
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
    },
]
CLAIMS = [
    {
        "id": "K1",
        "section": "t",
        "text": "oracle beats random",
        "figure": "succ",
        "checks": [{"metric": "eval_success_auc", "better": {"algorithm": "oracle"}, "worse": {"algorithm": "random"}}],
    },
    {
        "id": "K2",
        "section": "t",
        "text": "random beats oracle",
        "figure": "succ",
        "checks": [{"metric": "final_eval_success", "better": {"algorithm": "random"}, "worse": {"algorithm": "oracle"}}],
    },
    {
        "id": "K3",
        "section": "t",
        "text": "random stays under 10%",
        "checks": [{"metric": "final_eval_success", "select": {"algorithm": "random"}, "at_most": 0.1}],
    },
    {
        "id": "K4",
        "section": "t",
        "text": "one seed only",
        "checks": [
            {"metric": "final_eval_success", "select": {"algorithm": "oracle", "seed": 0, "env.reward": "dense"}, "at_least": 0.9}
        ],
    },
]


def write_suite(tmp_path, figures=FIGURES, claims=CLAIMS):
    suite = {
        "name": "rep",
        "algorithms": [{"name": "oracle"}, {"name": "random"}],
        "env": {"reward": ["sparse", "dense"], "horizon": 20},
        "seeds": [0, 1, 2],
        "budget": {"steps": 80},
        "evaluation": {"every": 40, "episodes": 10},
        "figures": figures,
        "claims": claims,
    }
    path = tmp_path / "rep.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path


@pytest.mark.slow
def test_report_renders_every_figure_and_gives_every_claim_a_verdict(tmp_path):
    path = write_suite(tmp_path)
    store = ResultStore(tmp_path / "results")
    suite = load_suite(path)
    run_suite(suite, store, LocalProcessExecutor(2), out=io.StringIO())
    # Drop one finished run: the report must name it as missing, not silently skip it.
    dropped = next(r for r in suite.runs if r.config.algorithm == "oracle" and r.config.env.reward == "sparse")
    store.log(dropped.run_id).unlink()
    out = tmp_path / "report"
    assert main(["report", str(path), "--results", str(store.root), "--out", str(out), "--no-pictures"]) == 0
    for figure in ("ret", "succ"):
        for suffix in ("png", "pdf"):
            assert (out / "figures" / f"{figure}.{suffix}").stat().st_size > 1000
    markdown = (out / "index.md").read_text()
    html = (out / "index.html").read_text()
    # The four claims are one family (the project's), so Holm adjusts each over all four.
    # Oracle (final success 1) against random (0) on runs of both rewards: two runs a seed, so
    # the sides are compared unpaired, 5 oracle runs against 6 random ones: p = 1 / C(11, 5).
    # K1's better side lacks the dropped run: it cannot hold until that run is back.
    assert "**K1** (t) — *oracle beats random* → **INCONCLUSIVE**" in markdown and "why not holds: runs missing" in markdown
    # K2 is contradicted with the smallest p of the four (4 / 462 after Holm): a fail stands with a run missing.
    assert "**K2** (t) — *random beats oracle* → **FAILS**" in markdown
    # K3: the six random runs all at 0, p = 1/64 by the sign-flip test, second smallest: 3 x 1/64 = 0.047.
    assert "**K3** (t) — *random stays under 10%* → **HOLDS**" in markdown
    assert (
        "primary endpoint (project family of 4): one-sided p 0.0156 for holds, 1 for fails; Holm-adjusted 0.0469 and 1"
        in markdown
    )
    assert "**K4** (t) — *one seed only* → **INCONCLUSIVE**" in markdown and "needs >= 2 seeds" in markdown
    assert "Claims: The project's own claims (beyond the paper): 1 holds, 1 fails, 2 inconclusive (of 4)." in markdown
    assert f"missing runs: {dropped.run_id}" in markdown and dropped.run_id in html
    assert "Runs: 11 of 12 done." in markdown
    assert "stable-baselines3 2.9.2" in markdown and "git commit" in markdown
    for claim in ("K1", "K2", "K3", "K4"):
        assert f"<b>{claim}</b>" in html
    # rliable's aggregates: the IQM column and a performance profile per figure; and a plot of
    # the per-seed differences for each claim that has them: K3's threshold (value against the
    # bound, seed by seed), not the unpaired comparisons K1 and K2 or K4's single seed.
    assert "final success IQM" in markdown
    for name in ("ret-profile.png", "succ-profile.png", "claim-K3-differences.png"):
        assert (out / "figures" / name).stat().st_size > 1000
        # The markdown links each image; the HTML carries it (it must open from a mail attachment).
        assert f"figures/{name}" in markdown and f"figures/{name}" not in html
        assert base64.b64encode((out / "figures" / name).read_bytes()).decode() in html
    for claim in ("K1", "K2", "K4"):
        assert not (out / "figures" / f"claim-{claim}-differences.png").exists()
    # The table's final return is the mean over seeds of each run's last 10 training episodes.
    assert "final return (last 10 episodes)" in markdown
    rows = {
        (r.panel, r.curve): r
        for r in summarize_figure(load_declarations(suite).figures[0], SuiteData(suite, store), np.random.default_rng(0))
    }
    random_sparse = [r for r in suite.runs if r.config.algorithm == "random" and r.config.env.reward == "sparse"]
    expected = np.mean([read_run(store.log(r.run_id)).episodes["return"].iloc[-10:].mean() for r in random_sparse])
    assert rows[("sparse", "random")].final_return.estimate == pytest.approx(expected)
    assert rows[("sparse", "random")].found == 3 and rows[("dense", "oracle")].final_return.estimate > expected
    # Steps to 90%: a number where every seed got there, "never" where none did.
    assert rows[("sparse", "random")].cells()[7] == "never" and rows[("sparse", "random")].reached == 0
    oracle = rows[("dense", "oracle")]
    assert oracle.reached == oracle.found and oracle.cells()[7] == oracle.steps_to_90.fmt(0)
    partial = dataclasses.replace(oracle, found=3, reached=2)
    assert partial.cells()[7] == f"{oracle.steps_to_90.fmt(0)} (1 censored)"


@pytest.mark.parametrize(
    "figures, claims, message",
    [
        (
            [{**FIGURES[1], "panels": [{"curves": [{"label": "x", "select": {"algorithm": "td3"}}]}]}],
            [],
            r"figures\[0\]\.panels\[0\]\.curves\[0\]\.select: selection \{'algorithm': 'td3'\} matches no run",
        ),
        (
            [{**FIGURES[1], "panels": [{"curves": [{"label": "x", "select": {"colour": "red"}}]}]}],
            [],
            r"unknown key\(s\) colour \(selectable: algorithm, label, seed",
        ),
        ([{**FIGURES[1], "y": "loss"}], [], r"figures\[0\]: key 'y'"),
        (FIGURES, [{**CLAIMS[0], "figure": "fig9"}], r"claims\[0\]\.figure: no figure 'fig9' \(declared: ret, succ\)"),
        (
            FIGURES,
            [{**CLAIMS[0], "checks": [{"metric": "eval_success_auc", "better": {"algorithm": "oracle"}}]}],
            r"claims\[0\]: key 'checks\[0\]': a comparison needs both better and worse",
        ),
        (
            FIGURES,
            [{**CLAIMS[0], "checks": [{"metric": "luck", "select": {"algorithm": "oracle"}, "at_least": 1}]}],
            r"claims\[0\]: key 'checks\[0\]\.metric\.name'",
        ),
        (
            FIGURES,
            [{**CLAIMS[2], "checks": [{"metric": "final_eval_success", "select": {"params.gain": 3.0}, "at_most": 0.1}]}],
            r"claims\[0\]\.checks\[0\]\.select: selection \{'params\.gain': 3\.0\} matches no run",
        ),
    ],
)
def test_declarations_reject_bad_selections_at_load_time(tmp_path, figures, claims, message):
    suite = load_suite(write_suite(tmp_path, figures, claims))
    with pytest.raises(ReachbenchError, match=message):
        load_declarations(suite)


def test_run_refuses_a_suite_with_a_bad_figure_before_running(tmp_path, capsys):
    bad = [{**FIGURES[1], "panels": [{"curves": [{"label": "x", "select": {"algorithm": "td3"}}]}]}]
    path = write_suite(tmp_path, bad, [])
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "matches no run" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_paper_suites_and_their_declarations_load():
    repo = Path(__file__).resolve().parent.parent
    for path in sorted(p for p in repo.glob("suites/**/*.yaml") if "tune" not in p.parts):
        for profile in (None, "quick", "paper"):
            suite = load_suite(path, profile)
            declarations = load_declarations(suite)
            assert suite.runs
            assert declarations.figures or path.name == "smoke.yaml"


def _first_yaml_block(document: str, tmp_path: Path) -> Path:
    text = (Path(__file__).resolve().parent.parent / document).read_text()
    path = tmp_path / "example.yaml"
    path.write_text(text.split("```yaml\n", 1)[1].split("```", 1)[0])
    return path


def test_the_readme_suite_example_is_valid(tmp_path):
    suite = load_suite(_first_yaml_block("README.md", tmp_path), "quick")
    assert len(suite.runs) == 2  # td3 and td3-her, one env, the quick profile's one seed
    assert load_declarations(suite).claims[0].id == "H1"


def test_the_manuals_suite_example_is_valid(tmp_path):
    suite = load_suite(_first_yaml_block("docs/suites.md", tmp_path), "quick")
    assert len(suite.runs) == 2 * 2 + 2 * 2 * 2 - 2 * 2 + 1  # td3, td3-her minus dense, oracle
    assert load_declarations(suite).claims[0].id == "C3"


@pytest.mark.slow
def test_two_suites_declaring_one_figure_or_claim_id_are_refused_before_anything_is_written(tmp_path, capsys):
    first = write_suite(tmp_path)
    (tmp_path / "other").mkdir()
    second = write_suite(tmp_path / "other", figures=FIGURES[1:], claims=[])  # its figure "succ" is first's too
    out = tmp_path / "report"
    argv = ["report", str(first), str(second), "--results", str(tmp_path / "results"), "--out", str(out), "--no-pictures"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{second}: figure id 'succ' is also declared in {first}; a report of both needs distinct ids" in err
    assert not (out / "index.md").exists()
    third = write_suite(tmp_path / "other", figures=[], claims=CLAIMS[2:3])  # claim K3
    assert main(["report", str(first), str(third), "--results", str(tmp_path / "results"), "--out", str(out)]) == 2
    assert "claim id 'K3' is also declared in" in capsys.readouterr().err
