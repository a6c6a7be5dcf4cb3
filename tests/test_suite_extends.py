"""Suites that extend a suite: the extended suite's runs keep their ids, the new rows run
under its protocol, their curves join its figures and their claims are judged beside its
own, and every way of breaking that is refused with the file and key."""

from pathlib import Path

import pytest
import yaml

from reachbench.cli.main import main
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.reports.report import build_report, build_sections
from reachbench.reports.report_spec import load_declarations
from reachbench.reports.sections import all_claims
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_suite_logs

REPO = Path(__file__).resolve().parent.parent


def write(path: Path, content: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


def base_suite(folder: Path, **overrides) -> Path:
    """`oracle` and `rnd` on dense reward, a figure with two panels and a claim about them."""
    suite = {
        "name": "base",
        "algorithms": [{"name": "oracle", "label": "oracle"}, {"name": "random", "label": "rnd"}],
        "env": {"reward": "dense", "horizon": 20},
        "seeds": [0, 1, 2, 3, 4],
        "budget": {"steps": 4000},
        "evaluation": {"every": 1000, "episodes": 10},
        "profiles": {"quick": {"seeds": [0], "budget": {"steps": 40}}, "paper": {"seeds": [0, 1, 2, 3, 4, 5]}},
        "figures": [
            {
                "id": "base-fig",
                "title": "success",
                "x": "steps",
                "y": "eval_success",
                "panels": [
                    {"title": "planners", "curves": [{"label": "Oracle", "select": {"label": "oracle"}}]},
                    {"title": "baselines", "curves": [{"label": "Random", "select": {"label": "rnd"}}]},
                ],
            }
        ],
        "claims": [
            {
                "id": "B1",
                "section": "base",
                "text": "the oracle beats random",
                "figure": "base-fig",
                "checks": [{"metric": "eval_success_auc", "better": {"label": "oracle"}, "worse": {"label": "rnd"}}],
            }
        ],
    }
    suite.update(overrides)
    return write(folder / "base.yaml", suite)


def extending(folder: Path, extends="../base/base.yaml", **overrides) -> Path:
    """An `oracle-slow` row (the oracle at another gain), a curve in the `planners` panel and a claim."""
    suite = {
        "name": "ext",
        "extends": extends,
        "algorithms": [{"name": "oracle", "label": "oracle-slow", "params": {"gain": 5.0}}],
        "figures": [
            {
                "extend": "base-fig",
                "panel": "planners",
                "curves": [{"label": "Oracle, gain 5", "select": {"label": "oracle-slow"}}],
            }
        ],
        "claims": [
            {
                "id": "E1",
                "section": "extension",
                "text": "the slow oracle is not worse than the oracle",
                "figure": "base-fig",
                "checks": [
                    {
                        "metric": "eval_success_auc",
                        "better": {"label": "oracle-slow"},
                        "worse": {"label": "oracle"},
                        "relation": "not_worse",
                        "margin": 0.1,
                    }
                ],
            }
        ],
    }
    suite.update(overrides)
    return write(folder / "ext.yaml", suite)


@pytest.fixture
def suites(tmp_path):
    return base_suite(tmp_path / "base"), extending(tmp_path / "mine")


@pytest.mark.slow
@pytest.mark.parametrize("profile", [None, "quick", "paper"])
def test_the_extended_suites_runs_keep_their_ids_and_the_new_row_runs_under_its_protocol(suites, profile):
    base_path, ext_path = suites
    base, ext = load_suite(base_path, profile), load_suite(ext_path, profile)
    assert [r.run_id for r in ext.runs[: len(base.runs)]] == [r.run_id for r in base.runs]
    new = ext.runs[len(base.runs) :]
    assert {r.label for r in new} == {"oracle-slow"} and len(new) == len(base.runs) // 2
    seeds = {None: [0, 1, 2, 3, 4], "quick": [0], "paper": [0, 1, 2, 3, 4, 5]}[profile]
    assert sorted(r.config.seed for r in new) == seeds
    for run in new:
        assert run.config.budget == base.runs[0].config.budget and run.config.evaluation == base.runs[0].config.evaluation
        assert run.config.env == base.runs[0].config.env and run.config.params["gain"] == 5.0
    assert ext.name == "ext" and ext.extends[0].path == base_path


def test_status_shows_the_extended_runs_done_from_their_logs_and_only_the_new_rows_missing(suites, tmp_path, capsys):
    base_path, ext_path = suites
    results = tmp_path / "reference"
    base = load_suite(base_path, "quick")
    assert write_suite_logs(base, results, lambda run: ([], [evaluation(0, 0, 0.0), evaluation(40, 2, 1.0)])) == 2
    assert main(["status", str(ext_path), "--profile", "quick", "--results", str(results)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"ext ({ext_path}, profile quick): 3 runs"
    status = {line.split()[2]: line.split()[0] for line in lines[1:4]}
    assert status == {"oracle": "done", "rnd": "done", "oracle-slow": "missing"}
    assert lines[4] == "  2 done, 1 missing, 0 failed"


@pytest.mark.slow
def test_the_extends_path_is_relative_to_the_extending_files_directory(suites, tmp_path, monkeypatch):
    _, ext_path = suites
    monkeypatch.chdir(tmp_path / "base")  # from anywhere: not the working directory's
    assert len(load_suite(ext_path).runs) == 15
    moved = extending(tmp_path, extends="base.yaml")
    with pytest.raises(
        ReachbenchError,
        match=r"ext\.yaml: extends: no suite file 'base\.yaml' \(an extends path is relative to the directory of the file that names it: looked for .*base\.yaml\)",
    ):
        load_suite(moved)
    listed = extending(tmp_path / "mine", extends=["../base/base.yaml", "nowhere.yaml"])
    with pytest.raises(ReachbenchError, match=r"ext\.yaml: extends\[1\]: no suite file 'nowhere\.yaml'"):
        load_suite(listed)


@pytest.mark.parametrize(
    "key, value",
    [
        ("seeds", [0]),
        ("budget", {"steps": 10}),
        ("evaluation", {"every": 0, "episodes": 1}),
        ("env", {"horizon": 10}),
        ("profiles", {"quick": {"seeds": [1]}}),
        ("include", [{"algorithm": {"name": "random"}, "seed": 9}]),
    ],
)
def test_an_extending_suite_may_not_set_the_protocol(tmp_path, key, value):
    base_suite(tmp_path / "base")
    path = extending(tmp_path / "mine", **{key: value})
    with pytest.raises(
        ReachbenchError,
        match=rf"ext\.yaml: '{key}' cannot be set in a suite that extends another: the protocol .* is the extended suite's",
    ):
        load_suite(path)


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            {"algorithms": [{"name": "random", "label": "rnd", "params": {}}]},
            r"ext\.yaml: algorithms\[0\]: label 'rnd' is a row of .*base\.yaml; give the new row a label of its own",
        ),
        (
            {"algorithms": [{"name": "oracle", "params": {"gain": 3.0}}], "figures": [], "claims": []},
            r"ext\.yaml: algorithms\[0\]: label 'oracle' is a row of",
        ),  # no label: its name is its label
        (
            {"algorithms": [{"name": "random", "label": "rnd2"}], "figures": [], "claims": []},
            r"ext\.yaml: algorithms\[0\] \(label 'rnd2'\) defines the same run as the entry labelled 'rnd'",
        ),
        (
            {"algorithms": [{"name": "oracle", "label": "x", "params": {"gain": "fast"}}]},
            r"ext\.yaml: algorithms\[0\]: algorithm 'oracle' params: key 'gain'",
        ),
        (
            {"exclude": [{"label": "oracle"}]},
            r"ext\.yaml: the run oracle \(oracle .* seed=0, id [0-9a-f]{16}\) of .*base\.yaml is not a run of this suite",
        ),
        ({"exclude": [{"label": "nobody"}]}, r"ext\.yaml: exclude\[0\]: \{'label': 'nobody'\} matches no run of the grid"),
        ({"extends": []}, r"ext\.yaml: key 'extends': List should have at least 1 item"),
        (
            {"colour": "red"},
            r"ext\.yaml: unknown key 'colour' \(allowed: name, description, extends, algorithms, exclude, figures, claims\)",
        ),
    ],
)
def test_rows_that_would_change_the_extended_suite_are_refused(tmp_path, overrides, message):
    base_suite(tmp_path / "base")
    with pytest.raises(ReachbenchError, match=message):
        load_suite(extending(tmp_path / "mine", **overrides))


@pytest.mark.slow
def test_an_exclude_of_the_extending_suite_drops_its_own_rows(tmp_path):
    base_suite(tmp_path / "base")
    path = extending(tmp_path / "mine", exclude=[{"label": "oracle-slow", "seed": 0}])
    assert sorted(r.config.seed for r in load_suite(path).runs if r.label == "oracle-slow") == [1, 2, 3, 4]


@pytest.mark.slow
def test_a_new_row_that_an_extended_selection_would_take_in_is_refused(tmp_path):
    figure = {
        "id": "by-algorithm",
        "title": "t",
        "x": "steps",
        "y": "eval_success",
        "panels": [{"curves": [{"label": "any oracle", "select": {"algorithm": "oracle"}}]}],
    }
    base_suite(tmp_path / "base", figures=[figure], claims=[])
    suite = load_suite(extending(tmp_path / "mine", figures=[], claims=[]))  # the oracle at gain 5
    with pytest.raises(
        ReachbenchError,
        match=r"ext\.yaml: the new row\(s\) oracle-slow would join the selection \{'algorithm': 'oracle'\} of .*base\.yaml's figure 'by-algorithm', curve 'any oracle'",
    ):
        load_declarations(suite)


@pytest.mark.slow
@pytest.mark.parametrize(
    "figure, message",
    [
        (
            {"extend": "nope", "curves": [{"label": "a", "select": {"label": "oracle-slow"}}]},
            r"ext\.yaml: figures\[0\]\.extend: no extended figure 'nope' \(declared: base-fig\)",
        ),
        (
            {"extend": "base-fig", "curves": [{"label": "a", "select": {"label": "oracle-slow"}}]},
            r"ext\.yaml: figures\[0\]\.panel: figure 'base-fig' has 2 panels; name one by title or index \(0: 'planners', 1: 'baselines'\)",
        ),
        (
            {"extend": "base-fig", "panel": "others", "curves": [{"label": "a", "select": {"label": "oracle-slow"}}]},
            r"ext\.yaml: figures\[0\]\.panel: figure 'base-fig' has no panel titled 'others'",
        ),
        (
            {"extend": "base-fig", "panel": 2, "curves": [{"label": "a", "select": {"label": "oracle-slow"}}]},
            r"ext\.yaml: figures\[0\]\.panel: figure 'base-fig' has no panel 2",
        ),
        (
            {"extend": "base-fig", "panel": 0, "curves": [{"label": "Oracle", "select": {"label": "oracle-slow"}}]},
            r"ext\.yaml: figures\[0\]\.curves\[0\]\.label: the panel already has a curve 'Oracle'",
        ),
        (
            {"extend": "base-fig", "panel": 0, "curves": [{"label": "a", "select": {"label": "oracle-fast"}}]},
            r"ext\.yaml: figures\[0\]\.curves\[0\]\.select: selection \{'label': 'oracle-fast'\} matches no run of the suite",
        ),
        (
            {"extend": "base-fig", "panel": 0, "curves": []},
            r"ext\.yaml: figures\[0\]: key 'curves': List should have at least 1 item",
        ),
        (
            {"id": "base-fig", "title": "t", "panels": [{"curves": [{"label": "a", "select": {"label": "oracle-slow"}}]}]},
            r"ext\.yaml: figures\[0\]: figure id 'base-fig' is also declared at .*base\.yaml: figure 'base-fig'",
        ),
    ],
)
def test_curves_in_an_extended_figure_are_checked_where_they_are_written(tmp_path, figure, message):
    base_suite(tmp_path / "base")
    suite = load_suite(extending(tmp_path / "mine", figures=[figure], claims=[]))
    with pytest.raises(ReachbenchError, match=message):
        load_declarations(suite)


@pytest.mark.slow
def test_an_extending_suites_claims_are_their_own_family(tmp_path):
    base_suite(tmp_path / "base")
    claim = {
        "id": "E1",
        "section": "s",
        "text": "t",
        "family": "paper",
        "checks": [{"metric": "eval_success_auc", "better": {"label": "oracle-slow"}, "worse": {"label": "oracle"}}],
    }
    with pytest.raises(
        ReachbenchError, match=r"ext\.yaml: claims\[0\]\.family: an extending suite's claims form their own family, 'extension'"
    ):
        load_suite(extending(tmp_path / "mine", claims=[claim]))
    with pytest.raises(ReachbenchError, match=r"ext\.yaml: claims\[0\]: claim id 'B1' is also declared at"):
        load_declarations(load_suite(extending(tmp_path / "mine", claims=[{**claim, "id": "B1", "family": "extension"}])))
    plain = base_suite(
        tmp_path / "plain",
        claims=[
            {
                **claim,
                "family": "extension",
                "checks": [{"metric": "eval_success_auc", "better": {"label": "oracle"}, "worse": {"label": "rnd"}}],
            }
        ],
    )
    with pytest.raises(
        ReachbenchError, match=r"base\.yaml: claims\[0\]\.family: 'extension' is the family of an extending suite's claims"
    ):
        load_declarations(load_suite(plain))


@pytest.mark.slow
def test_several_extended_suites_must_share_one_protocol(tmp_path):
    base_suite(tmp_path / "base")
    other = {
        "name": "other",
        "algorithms": [{"name": "oracle", "label": "oracle-gain-2", "params": {"gain": 2.0}}],
        "env": {"reward": "dense", "horizon": 20},
        "seeds": [0, 1, 2, 3, 4],
        "budget": {"steps": 4000},
        "evaluation": {"every": 1000, "episodes": 10},
        "profiles": {"quick": {"seeds": [0], "budget": {"steps": 40}}, "paper": {"seeds": [0, 1, 2, 3, 4, 5]}},
    }
    write(tmp_path / "base/other.yaml", other)
    both = load_suite(extending(tmp_path / "mine", extends=["../base/base.yaml", "../base/other.yaml"]), "quick")
    assert [r.label for r in both.runs] == ["oracle", "rnd", "oracle-gain-2", "oracle-slow"]
    write(tmp_path / "base/other.yaml", {**other, "budget": {"steps": 3000}})
    with pytest.raises(
        ReachbenchError,
        match=r"ext\.yaml: extends: .*base\.yaml and .*other\.yaml differ in 'budget'; the suites one file extends must share one protocol",
    ):
        load_suite(tmp_path / "mine/ext.yaml")


@pytest.mark.slow
def test_a_suite_may_extend_an_extending_suite_but_not_in_a_cycle(tmp_path):
    base_suite(tmp_path / "base")
    extending(tmp_path / "mine")
    deeper = write(
        tmp_path / "mine/deeper.yaml",
        {
            "name": "deeper",
            "extends": "ext.yaml",
            "algorithms": [{"name": "oracle", "label": "oracle-gain-2", "params": {"gain": 2.0}}],
            "figures": [
                {"extend": "base-fig", "panel": "planners", "curves": [{"label": "gain 2", "select": {"label": "oracle-gain-2"}}]}
            ],
        },
    )
    suite = load_suite(deeper)
    assert [r.label for r in suite.runs[::5]] == ["oracle", "rnd", "oracle-slow", "oracle-gain-2"]
    figure = load_declarations(suite).figures[0]
    assert [c.label for c in figure.panels[0].curves] == ["Oracle", "Oracle, gain 5", "gain 2"]
    assert [c.id for c in load_declarations(suite).claims] == ["B1", "E1"]
    write(tmp_path / "mine/a.yaml", {"name": "a", "extends": "b.yaml"})
    write(tmp_path / "mine/b.yaml", {"name": "b", "extends": "a.yaml"})
    with pytest.raises(
        ReachbenchError, match=r"b\.yaml: extends: 'a\.yaml' extends, directly or through others, .*b\.yaml itself"
    ):
        load_suite(tmp_path / "mine/a.yaml")


def successes(level: float) -> list[dict]:
    """Evaluations every 1000 steps rising to `level`, and one training episode."""
    return [evaluation(1000 * i, 50 * i, min(level, 0.25 * i), goals=10) for i in range(5)]


@pytest.mark.slow
def test_the_report_draws_the_new_row_in_the_extended_figure_and_judges_its_claim_beside_the_extended_ones(suites, tmp_path):
    base_path, ext_path = suites
    ext = load_suite(ext_path)
    level = {"oracle": 1.0, "rnd": 0.0, "oracle-slow": 0.9}

    def make(run):
        jitter = 0.02 * run.config.seed  # seeds differ, or the exact tests have no spread to read
        return [episode(0, "oracle", -5.0, True, length=20)], successes(level[run.label] - jitter if level[run.label] else 0.0)

    results = tmp_path / "results"
    assert write_suite_logs(ext, results, make) == 15
    store = ResultStore(results)
    [section] = build_sections([ext], store, tmp_path / "report")
    [figure] = section.figures
    assert [[c.label for c in p.curves] for p in figure.figure.panels] == [["Oracle", "Oracle, gain 5"], ["Random"]]
    assert [(e.curve, len(e.found)) for e in figure.runs] == [("Oracle", 5), ("Oracle, gain 5", 5), ("Random", 5)]
    curves = (tmp_path / "report/data/base-fig-curves.csv").read_text()
    assert "Oracle, gain 5" in curves
    claims = {c.claim.id: c for c in all_claims([section])}
    assert claims["E1"].claim.family_name == "extension" and claims["E1"].family_size == 1
    assert claims["E1"].verdict == "holds"  # 0.9 - 0.02 s: within 0.1 of the oracle
    # The extended claim's verdict and adjusted p-value are those of the extended suite's own report.
    [alone] = build_sections([load_suite(base_path)], store, tmp_path / "report-base")
    [b1] = all_claims([alone])
    assert (
        (claims["B1"].verdict, claims["B1"].adjusted_p_holds)
        == (b1.verdict, b1.adjusted_p_holds)
        == ("holds", b1.adjusted_p_holds)
    )
    assert claims["B1"].family_size == b1.family_size == 1
    page = (build_report([ext], store, tmp_path / "page", link_logs=False).with_suffix(".md")).read_text()
    assert f"## Suite `ext` ({ext_path})" in page
    assert "The extending suite's claims (its own rows against the extended suite's):" in page and "**E1**" in page


def test_the_plugin_examples_extending_suite_declares_the_sac_her_row_beside_fig8(tmp_path):
    # The plugin need not be installed to read the file: what it declares is checked here,
    # its expansion (which loads the plugin) in test_plugins.
    data = yaml.safe_load((REPO / "examples/plugin-sac-her/fig8-sac-her.yaml").read_text())
    fig8 = yaml.safe_load((REPO / "suites/paper/fig8.yaml").read_text())
    assert (REPO / "examples/plugin-sac-her" / data["extends"]).resolve() == (REPO / "suites/paper/fig8.yaml").resolve()
    assert [a["label"] for a in data["algorithms"]] == ["sac-her"]
    [extension] = data["figures"]
    assert extension["extend"] == "fig8" and extension["panel"] in [p["title"] for p in fig8["figures"][0]["panels"]]
    alg3 = next(
        a["label"]
        for a in fig8["algorithms"]
        if a["name"] == "mbmf-mppi" and "prior" not in a["params"] and "samples" not in a["params"]
    )
    sides = {(c["better"]["label"], c["worse"]["label"]) for c in data["claims"][0]["checks"]}
    assert sides == {("sac-her", alg3)}
