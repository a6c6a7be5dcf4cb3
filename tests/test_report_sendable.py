"""A report that can be sent: images embedded in the HTML, CSV files per figure, run logs
linked by relative path, each curve's non-default params, and a note where a figure's runs
come from different commits or algorithm versions. Synthetic logs, no pictures."""

import base64
import csv
import html
import re
from pathlib import Path

import pytest
import yaml

from reachbench.core.suite import load_suite
from reachbench.reports.data import SuiteData
from reachbench.reports.export import CURVE_COLUMNS, write_figure_csvs
from reachbench.reports.report import build_report
from reachbench.reports.report_spec import load_declarations
from reachbench.reports.runs import curve_runs, mixed_provenance_note, non_default_params
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_log

SEEDS = (0, 1, 2)
SUCCESS = {"tuned": 0.5, "default": 0.2, "floor": 0.0}  # final success of seed 0; each seed adds 0.1
FIGURES = [
    {
        "id": "succ",
        "title": "Success",
        "x": "steps",
        "y": "eval_success",
        "panels": [
            {
                "title": "all",
                "curves": [
                    {"label": "tuned", "select": {"label": "tuned"}},
                    {"label": "default", "select": {"label": "default"}},
                    {"label": "floor", "select": {"label": "floor"}},
                ],
            }
        ],
    },
    {
        "id": "ret",
        "title": "Return",
        "x": "episodes",
        "y": "return",
        "panels": [{"curves": [{"label": "tuned", "select": {"label": "tuned"}}]}],
    },
]
SEED_COLUMNS = (
    "figure",
    "panel",
    "curve",
    "run_id",
    "seed",
    "status",
    "final_eval_success",
    "final_eval_reached",
    "eval_success_auc",
    "steps_to_success_0.9",
    "final_return_last_10",
    "steps_to_success_0.9_censored",
)


def make_suite(tmp_path: Path):
    path = tmp_path / "send.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "send",
                "seeds": list(SEEDS),
                "budget": {"steps": 100},
                "evaluation": {"every": 50, "episodes": 10},
                "env": {"reward": "sparse", "horizon": 50},
                "algorithms": [
                    {"name": "oracle", "label": "tuned", "params": {"gain": 4.0}},
                    {"name": "oracle", "label": "default", "params": {"gain": 10.0}},  # the default, spelled out
                    {"name": "random", "label": "floor", "params": {"fail_how": "raise"}},
                ],
                "figures": FIGURES,
            }
        )
    )
    return load_suite(path)


def final_success(run) -> float:
    return round(SUCCESS[run.label] + 0.1 * run.config.seed, 1)


def write_logs(suite, store: ResultStore, commit_of=lambda run: "abc", version_of=lambda run: "0.1.0", skip=()):
    for run in suite.runs:
        if (run.label, run.config.seed) in skip:
            continue
        episodes = [episode(i, "policy", -40.0 + i + run.config.seed, False) for i in range(2)]
        evaluations = [evaluation(0, 0, 0.0), evaluation(50, 1, final_success(run) / 2), evaluation(100, 2, final_success(run))]
        provenance = {
            "git_commit": commit_of(run),
            "algorithm_source": {"distribution": "reachbench", "version": version_of(run)},
        }
        write_log(store.root, run.config, episodes, evaluations, provenance=provenance)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as stream:
        return list(csv.DictReader(stream))


def attributes(page: str, name: str) -> list[str]:
    return re.findall(rf"""\b{name}=['"]([^'"]*)['"]""", page)


@pytest.fixture
def report(tmp_path):
    suite = make_suite(tmp_path)
    store = ResultStore(tmp_path / "results")
    write_logs(
        suite, store, commit_of=lambda run: "def" if (run.label, run.config.seed) == ("floor", 2) else "abc", skip={("floor", 1)}
    )
    out = tmp_path / "reports" / "send"
    build_report([suite], store, out)
    return suite, store, out


@pytest.mark.slow
def test_the_html_embeds_every_image_and_links_none(report):
    suite, store, out = report
    page = (out / "index.html").read_text()
    sources = attributes(page, "src")
    # Figures, profiles: every image is in the page itself.
    assert len(sources) == 2 + 2 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert base64.b64decode(sources[0].split(",", 1)[1]) == (out / "figures" / "succ.png").read_bytes()
    links = attributes(page, "href")
    assert links and not [h for h in links if re.search(r"\.(png|gif|jpe?g|svg|pdf)$", h, re.I) or h.startswith("http")]
    # The markdown page keeps relative image links, for a code host.
    assert "![succ](figures/succ.png)" in (out / "index.md").read_text()


@pytest.mark.slow
def test_each_figure_has_a_row_per_seed_and_its_curves_in_long_format(report):
    suite, store, out = report
    markdown, page = (out / "index.md").read_text(), (out / "index.html").read_text()
    for figure in ("succ", "ret"):
        for kind in ("seeds", "curves"):
            assert f"[{figure}-{kind}.csv](data/{figure}-{kind}.csv)" in markdown
            assert f"href='data/{figure}-{kind}.csv'" in page
    rows = read_csv(out / "data" / "succ-seeds.csv")
    assert tuple(rows[0]) == SEED_COLUMNS
    assert [(r["curve"], r["seed"], r["status"]) for r in rows] == [
        ("tuned", "0", "done"),
        ("tuned", "1", "done"),
        ("tuned", "2", "done"),
        ("default", "0", "done"),
        ("default", "1", "done"),
        ("default", "2", "done"),
        ("floor", "0", "done"),
        ("floor", "2", "done"),
        ("floor", "1", "missing"),
    ]
    by_run = {r["run_id"]: r for r in rows}
    for run in suite.runs:
        row = by_run[run.run_id]
        if row["status"] == "missing":
            assert row["final_eval_success"] == row["final_return_last_10"] == ""
            continue
        assert float(row["final_eval_success"]) == pytest.approx(final_success(run))
        assert float(row["final_return_last_10"]) == pytest.approx(-40.0 + 0.5 + run.config.seed)  # mean of 2 episodes
        assert row["steps_to_success_0.9_censored"] == str(final_success(run) < 0.9)
    curves = read_csv(out / "data" / "succ-curves.csv")
    assert tuple(curves[0]) == CURVE_COLUMNS and len(curves) == 8 * 3  # 8 done runs, 3 evaluations each
    tuned_1 = [(float(r["x"]), float(r["y"])) for r in curves if r["curve"] == "tuned" and r["seed"] == "1"]
    assert tuned_1 == [(0.0, 0.0), (50.0, pytest.approx(0.3)), (100.0, pytest.approx(0.6))]
    returns = read_csv(out / "data" / "ret-curves.csv")
    assert [(r["seed"], r["x"], r["y"]) for r in returns[:2]] == [("0", "1.0", "-40.0"), ("0", "2.0", "-39.0")]
    assert len(returns) == 3 * 2 and len(read_csv(out / "data" / "ret-seeds.csv")) == 3


@pytest.mark.slow
def test_run_logs_are_linked_by_a_relative_path_that_resolves(report):
    suite, store, out = report
    done = {store.log(r.run_id).resolve() for r in suite.runs if store.log(r.run_id).exists()}
    assert len(done) == 8
    page = (out / "index.html").read_text()
    markdown_links = re.findall(r"\]\(([^)]+\.mcap)\)", (out / "index.md").read_text())
    for links in (markdown_links, [h for h in attributes(page, "href") if h.endswith(".mcap")]):
        assert links and all(link.startswith("../../results/") for link in links)
        assert {(out / link).resolve() for link in links} == done


@pytest.mark.slow
def test_the_runs_table_lists_only_params_that_differ_from_the_defaults(report):
    suite, store, out = report
    assert non_default_params("oracle", {"gain": 10.0}) == {}
    assert non_default_params("oracle", {"gain": 4.0}) == {"gain": 4.0}
    entries = {e.curve: e for e in curve_runs(load_declarations(suite).figures[0], SuiteData(suite, store))}
    assert entries["tuned"].changed == {"gain": ("4",)} and entries["tuned"].params_cell() == "gain=4"
    assert entries["default"].params_cell() == entries["floor"].params_cell() == "defaults"
    assert (len(entries["floor"].found), entries["floor"].missing) == (2, 1)
    markdown = (out / "index.md").read_text()
    assert "| all | tuned | oracle | mujoco/sparse/random/h50 | gain=4 | 3/3 |" in markdown
    assert "| all | default | oracle | mujoco/sparse/random/h50 | defaults | 3/3 |" in markdown
    assert "| all | floor | random | mujoco/sparse/random/h50 | defaults | 2/3 |" in markdown


@pytest.mark.slow
def test_a_figure_with_runs_from_two_commits_says_so_next_to_it(report):
    suite, store, out = report
    markdown = (out / "index.md").read_text()
    note = "Mixed provenance: this figure's runs come from 2 harness commits: abc (7 runs), def (1 run)."
    succ, ret = markdown.split("### Success", 1)[1].split("### Return", 1)
    # Right under the figure's image, and only in the figure whose runs differ.
    assert succ.split("\n\n")[1:3] == ["![succ](figures/succ.png)", f"**{note}**"]
    assert "Mixed provenance" not in ret
    assert f"<p class='mixed'>{html.escape(note)}</p>" in (out / "index.html").read_text()


@pytest.mark.slow
def test_agreeing_runs_get_no_note_and_two_versions_of_an_algorithm_get_one(tmp_path):
    suite = make_suite(tmp_path)
    store = ResultStore(tmp_path / "results")
    write_logs(suite, store)
    build_report([suite], store, tmp_path / "same")
    assert "Mixed provenance" not in (tmp_path / "same" / "index.md").read_text()
    assert "Mixed provenance" not in (tmp_path / "same" / "index.html").read_text()
    write_logs(suite, store, version_of=lambda run: "0.2.0" if run.config.seed == 0 and run.label == "tuned" else "0.1.0")
    runs = SuiteData(suite, store).select({"algorithm": "oracle"}).found
    assert mixed_provenance_note(runs) == (
        "Mixed provenance: this figure's runs come from 2 versions of oracle: reachbench 0.1.0 (5 runs), reachbench 0.2.0 (1 run)."
    )


def test_a_sweep_figure_writes_the_swept_value_and_its_metric_per_run(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "sweep",
                "seeds": [0, 1],
                "budget": {"steps": 100},
                "evaluation": {"every": 100, "episodes": 10},
                "algorithms": [{"name": "oracle", "axes": {"gain": [1.0, 4.0]}}],
                "figures": [
                    {
                        "id": "sw",
                        "title": "Success against gain",
                        "x": "params.gain",
                        "y": "final_eval_success",
                        "panels": [{"curves": [{"label": "oracle", "select": {"algorithm": "oracle"}}]}],
                    }
                ],
            }
        )
    )
    suite = load_suite(path)
    store = ResultStore(tmp_path / "results")
    for run in suite.runs:  # success 0.1 * gain + 0.1 * seed
        success = round(0.1 * run.config.params["gain"] + 0.1 * run.config.seed, 1)
        write_log(store.root, run.config, [], [evaluation(0, 0, 0.0), evaluation(100, 2, success)])
    figure = load_declarations(suite).figures[0]
    seeds_csv, curves_csv = write_figure_csvs(figure, SuiteData(suite, store), tmp_path / "data")
    rows = read_csv(seeds_csv)
    assert tuple(rows[0]) == ("figure", "panel", "curve", "run_id", "seed", "status", "params.gain", "final_eval_success")
    assert sorted((r["params.gain"], r["seed"], float(r["final_eval_success"])) for r in rows) == [
        ("1.0", "0", 0.1),
        ("1.0", "1", pytest.approx(0.2)),
        ("4.0", "0", 0.4),
        ("4.0", "1", 0.5),
    ]
    points = sorted((float(r["x"]), float(r["y"]), r["seed"]) for r in read_csv(curves_csv))
    assert points == [(1.0, 0.1, "0"), (1.0, pytest.approx(0.2), "1"), (4.0, 0.4, "0"), (4.0, 0.5, "1")]
