"""The report's pages, byte for byte: `index.md`, `index.html` and the README's claims table
of a small synthetic suite (three algorithms, a figure of two panels and one of one, claims
of several kinds: thresholds, a comparison paired by seed, one with a run missing, setup
differences, caveats and a rationale), compared with the golden files in tests/golden/.

What legitimately varies between machines and days is normalised first: the "Made ... at
git commit ..." line, the versions, CPUs and run time read from the logs, the payload of
every data: URI and the temporary directory. Anything else a page changes fails here.

When a page is meant to change, regenerate the golden files and review their diff:

    REACHBENCH_UPDATE_GOLDEN=1 python -m pytest tests/test_report_pages.py
"""

from __future__ import annotations

import difflib
import os
import re
from pathlib import Path

import pytest
import yaml
from PIL import Image

from reachbench.cli.main import main
from reachbench.core.suite import SuiteRun, load_suite
from reachbench.render import Rendering
from reachbench.reports import report as report_module
from reachbench.reports.pictures import CurvePicture, chosen_runs
from reachbench.testing.synthetic_logs import episode, evaluation, write_log

GOLDEN = Path(__file__).resolve().parent / "golden"
UPDATE = os.environ.get("REACHBENCH_UPDATE_GOLDEN") == "1"

#: Final evaluation success per (label, seed); the tuned run of seed 5 is never written.
FINAL_SUCCESS = {
    "oracle": (0.9, 1.0, 0.9, 1.0, 0.8, 1.0),
    "random": (0.1, 0.0, 0.2, 0.1, 0.0, 0.1),
    "tuned": (0.6, 0.7, 0.5, 0.8, 0.6, None),
}
SUITE = {
    "name": "golden",
    "description": "A synthetic suite whose pages are kept as golden files.",
    "algorithms": [
        {"name": "oracle", "label": "oracle"},
        {"name": "random", "label": "random"},
        {"name": "oracle", "label": "tuned", "params": {"gain": 4.0}},
    ],
    "env": {"reward": "sparse", "horizon": 20},
    "seeds": [0, 1, 2, 3, 4, 5],
    "budget": {"steps": 100},
    "evaluation": {"every": 50, "episodes": 10},
    "figures": [
        {
            "id": "succ",
            "title": "Success rate",
            "x": "steps",
            "y": "eval_success",
            "caption": "Evaluation success over real steps.",
            "panels": [
                {
                    "title": "baselines",
                    "curves": [
                        {"label": "oracle", "select": {"label": "oracle"}},
                        {"label": "random", "select": {"label": "random"}},
                    ],
                },
                {"title": "tuned", "curves": [{"label": "tuned", "select": {"label": "tuned"}}]},
            ],
        },
        {
            "id": "ret",
            "title": "Training return",
            "x": "episodes",
            "y": "return",
            "panels": [{"curves": [{"label": "oracle", "select": {"label": "oracle"}}]}],
        },
    ],
    "claims": [
        {
            "id": "C1",
            "section": "4.1",
            "text": "The oracle beats random.",
            "figure": "succ",
            "rationale": "Final success is what the paper's\nfigure shows at its right edge.",
            "checks": [{"metric": "final_eval_success", "better": {"label": "oracle"}, "worse": {"label": "random"}}],
        },
        {
            "id": "C2",
            "section": "4.2",
            "text": "Random beats the oracle.",
            "figure": "succ",
            "setup_differences": ["20-step episodes, not 50"],
            "checks": [{"metric": "final_eval_success", "better": {"label": "random"}, "worse": {"label": "oracle"}}],
        },
        {
            "id": "P1",
            "section": "project",
            "text": "Random stays under 30%.",
            "caveats": ["a floor, not a baseline"],
            "checks": [{"metric": "final_eval_success", "select": {"label": "random"}, "at_most": 0.3}],
        },
        {
            "id": "P2",
            "section": "project",
            "text": "Tuning beats random | by a margin.",
            "figure": "succ",
            "caveats": ["one tuned run is missing"],
            "checks": [
                {"metric": "final_eval_success", "better": {"label": "tuned"}, "worse": {"label": "random"}, "primary": True},
                {"metric": "eval_success_auc", "better": {"label": "tuned"}, "worse": {"label": "random"}},
            ],
        },
        {
            "id": "P3",
            "section": "project",
            "text": "The oracle reaches 95%.",
            "checks": [{"metric": "final_eval_success", "select": {"label": "oracle"}, "at_least": 0.95}],
        },
    ],
}
README = "# A project\n\nIntro.\n\n<!-- replication-table:start -->\n<!-- replication-table:end -->\n\nAfter.\n"


def _normalise(text: str, tmp_path: Path) -> str:
    """The page without what varies by machine, day and library version."""
    text = re.sub(
        r"Made .*? at git commit \S+ \(Python [^)]*\)\.", "Made <time> at git commit <commit> (Python <version>).", text
    )
    text = re.sub(r"Versions in the run logs: [^<\n]*", "Versions in the run logs: <versions>", text)
    text = re.sub(r"CPUs in the run logs: [^<\n]*", "CPUs in the run logs: <cpus>", text)
    text = re.sub(r"Run time: [^<\n]*", "Run time: <run time>", text)
    text = re.sub(r"data:(image/[a-z]+);base64,[A-Za-z0-9+/=]*", r"data:\1;base64,<payload>", text)
    for root in {str(tmp_path.resolve()), str(tmp_path)}:
        text = text.replace(root, "<tmp>")
    return text


def _assert_golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return
    expected = path.read_text(encoding="utf-8")
    if text != expected:
        diff = "".join(difflib.unified_diff(expected.splitlines(True), text.splitlines(True), f"golden/{name}", "rendered"))
        pytest.fail(f"{name} differs from its golden file (REACHBENCH_UPDATE_GOLDEN=1 regenerates it):\n{diff[:20000]}")


def _write_logs(runs: list[SuiteRun], results: Path) -> None:
    for run in runs:
        final = FINAL_SUCCESS[run.label][run.config.seed]
        if final is None:
            continue
        # One tuned run from another commit: the figure notes its mixed provenance.
        commit = "4567def" if (run.label, run.config.seed) == ("tuned", 0) else "0123abc"
        episodes = [
            episode(i, "policy", -20.0 + 3 * i * final + run.config.seed, i >= 3 and final > 0.5, length=20) for i in range(5)
        ]
        evaluations = [evaluation(0, 0, 0.0), evaluation(50, 2, round(final / 2, 1)), evaluation(100, 5, final)]
        provenance = {"git_commit": commit, "algorithm_source": {"distribution": "reachbench", "version": "0.1.0"}}
        write_log(results, run.config, episodes, evaluations, provenance=provenance)


def _suite_file(tmp_path: Path, suite: dict) -> Path:
    path = tmp_path / "suites" / f"{suite['name']}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(suite, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.slow
def test_the_pages_and_the_readme_table_match_their_golden_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the suite's path is printed as given: relative, the same on every machine
    path = _suite_file(tmp_path, SUITE).relative_to(tmp_path)
    _write_logs(load_suite(path).runs, tmp_path / "results")
    readme = tmp_path / "README.md"
    readme.write_text(README, encoding="utf-8")
    argv = ["report", str(path), "--results", "results", "--out", "report", "--no-pictures", "--readme", str(readme)]
    assert main(argv) == 0
    _assert_golden("report.md", _normalise((tmp_path / "report" / "index.md").read_text(encoding="utf-8"), tmp_path))
    _assert_golden("report.html", _normalise((tmp_path / "report" / "index.html").read_text(encoding="utf-8"), tmp_path))
    _assert_golden("README.md", _normalise(readme.read_text(encoding="utf-8"), tmp_path))


PICTURES_SUITE = {
    "name": "pictured",
    "algorithms": [
        {"name": "oracle", "label": "oracle"},
        {"name": "random", "label": "random"},
        {"name": "oracle", "label": "tuned", "params": {"gain": 4.0}},
    ],
    "env": {"reward": "sparse", "horizon": 20},
    "seeds": [0, 1],
    "budget": {"steps": 100},
    "evaluation": {"every": 50, "episodes": 10},
    "figures": [
        # oracle is rendered, random's rendering fails, tuned has no finished run.
        {
            "id": "succ",
            "title": "Success rate",
            "x": "steps",
            "y": "eval_success",
            "panels": [
                {
                    "curves": [
                        {"label": "oracle", "select": {"label": "oracle"}},
                        {"label": "random", "select": {"label": "random"}},
                        {"label": "tuned", "select": {"label": "tuned"}},
                    ]
                }
            ],
        },
        # The same oracle run again: the HTML page carries its animation once and links to it here.
        {
            "id": "ret",
            "title": "Training return",
            "x": "episodes",
            "y": "return",
            "panels": [{"title": "again", "curves": [{"label": "oracle", "select": {"label": "oracle"}}]}],
        },
    ],
}


def _fake_render_pictures(figures, store, out_dir: Path) -> list[list[CurvePicture]]:
    """Pictures as `render_pictures` gives them, without a simulator: the oracle's run is
    "rendered" as a one-frame GIF and filmstrip, every other run's rendering fails."""
    out_dir.mkdir(parents=True, exist_ok=True)
    pictures = []
    for figure, data in figures:
        shown = []
        for panel, curve, run in chosen_runs(figure, data):
            if run is None:
                shown.append(CurvePicture(panel, curve, None, None, "no finished run"))
            elif run.run.label != "oracle":
                shown.append(CurvePicture(panel, curve, run, None, "the replay left the workspace"))
            else:
                animation, filmstrip = out_dir / f"{run.run.run_id}.gif", out_dir / f"{run.run.run_id}.filmstrip.png"
                Image.new("RGB", (4, 3), "white").save(animation)
                Image.new("RGB", (8, 3), "white").save(filmstrip)
                rendering = Rendering(
                    store.log(run.run.run_id),
                    run.run.run_id,
                    "mujoco",
                    animation,
                    filmstrip,
                    1,
                    (4, 3),
                    (8, 3),
                    [0, 1],
                    [True, False],
                    [[0], [0]],
                    0.0,
                )
                shown.append(CurvePicture(panel, curve, run, rendering))
        pictures.append(shown)
    return pictures


@pytest.mark.slow
def test_the_pages_with_pictures_match_their_golden_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(report_module, "render_pictures", _fake_render_pictures)
    path = _suite_file(tmp_path, PICTURES_SUITE).relative_to(tmp_path)
    _write_logs([r for r in load_suite(path).runs if r.label != "tuned"], tmp_path / "results")
    assert main(["report", str(path), "--results", "results", "--out", "report", "--no-log-links"]) == 0
    _assert_golden("pictures.md", _normalise((tmp_path / "report" / "index.md").read_text(encoding="utf-8"), tmp_path))
    _assert_golden("pictures.html", _normalise((tmp_path / "report" / "index.html").read_text(encoding="utf-8"), tmp_path))
