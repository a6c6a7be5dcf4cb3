"""Figures: ragged tails, reachability curves, sweep figures and their tables, the
performance profile and the probability-of-improvement plots."""

import numpy as np
import pandas as pd
import pytest
import yaml

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.reports import plots
from reachbench.reports.curves import aggregate, run_curve
from reachbench.reports.data import SuiteData
from reachbench.reports.metrics import RunData
from reachbench.reports.plots import RAGGED_NOTE
from reachbench.reports.report import build_report, build_sections
from reachbench.reports.report_spec import load_declarations
from reachbench.reports.tables import figure_table
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_suite_logs


def test_the_band_ends_where_fewer_than_all_seeds_remain():
    x = np.arange(1.0, 6.0)
    long, short = (x, np.array([0.0, 0.2, 0.4, 0.6, 0.8])), (x[:3], np.array([1.0, 1.0, 1.0]))
    # Different x: the seeds are sampled on a common grid, which runs past the short one's end.
    result = aggregate([long, short], np.random.default_rng(0))
    tail = result.x > 3.0
    assert result.ragged and not result.complete[tail].any() and result.complete[~tail].all()
    assert np.isnan(result.low[tail]).all() and np.isnan(result.high[tail]).all()
    assert not np.isnan(result.low[~tail]).any()
    # The mean there is the survivor's own value, which the renderer draws dashed.
    np.testing.assert_allclose(result.mean[tail], 0.2 * (np.floor(result.x[tail]) - 1))
    same = aggregate([long, (x, long[1] + 0.1)], np.random.default_rng(0))
    assert not same.ragged and not np.isnan(same.low).any()


def test_curves_without_the_quantity_are_left_out_not_drawn_as_zero():
    evaluations = pd.DataFrame([evaluation(0, 0, 0.0), evaluation(100, 2, 1.0, reached=1.0)])
    old = RunData(pd.DataFrame(), evaluations.drop(columns=["reached_rate"]), 100)
    new = RunData(pd.DataFrame(), evaluations, 100)
    figure = load_declarations_figure({"y": "eval_reached"})
    curve = figure.panels[0].curves[0]
    np.testing.assert_allclose(run_curve(new, figure, curve)[1], [0.0, 1.0])
    assert np.isnan(run_curve(old, figure, curve)[1]).all()
    result = aggregate([run_curve(r, figure, curve) for r in (old, new, new)], np.random.default_rng(0))
    assert result.seeds == 2 and not result.ragged


def load_declarations_figure(overrides):
    from reachbench.reports.report_spec import FigureSpec

    base = {"id": "f", "title": "t", "x": "episodes", "panels": [{"curves": [{"label": "a", "select": {"label": "a"}}]}]}
    return FigureSpec.model_validate({**base, **overrides})


def sweep_suite(tmp_path, figures, seeds=(0, 1, 2)):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "sweep",
                "seeds": list(seeds),
                "budget": {"steps": 2000},
                "evaluation": {"every": 1000, "episodes": 10},
                "algorithms": [
                    {"name": "oracle", "label": "planner", "axes": {"gain": [1.0, 4.0, 16.0]}},
                    {"name": "random", "label": "floor"},
                ],
                "env": {"reward": ["dense", "sparse"], "horizon": 50},
                "figures": figures,
                "claims": [
                    {
                        "id": "S1",
                        "section": "t",
                        "text": "dense needs less gain",
                        "figure": figures[0]["id"] if figures else None,
                        "checks": [
                            {
                                "metric": {"name": "param_to_reach", "param": "gain", "of": "final_eval_success", "level": 0.9},
                                "better": {"label": "planner", "env.reward": "dense"},
                                "worse": {"label": "planner", "env.reward": "sparse"},
                            }
                        ],
                    }
                ],
            }
        )
    )
    return load_suite(path)


SWEEP = {
    "id": "sweep",
    "title": "Success against gain",
    "x": "params.gain",
    "y": "final_eval_success",
    "xscale": "log",
    "panels": [
        {
            "curves": [
                {"label": "dense", "select": {"label": "planner", "env.reward": "dense"}},
                {"label": "sparse", "select": {"label": "planner", "env.reward": "sparse"}},
            ]
        }
    ],
}


def success_by_gain(run):
    """Dense reaches 1.0 at gain 4; sparse climbs slower; seeds differ by 0.1."""
    if run.label == "floor":
        return [], [evaluation(0, 0, 0.0), evaluation(1000, 20, 0.0)]
    gain, seed = run.config.params["gain"], run.config.seed
    level = {1.0: 0.3, 4.0: 1.0, 16.0: 1.0} if run.config.env.reward == "dense" else {1.0: 0.0, 4.0: 0.3, 16.0: 0.9}
    return [], [evaluation(0, 0, 0.0, goals=100), evaluation(1000, 20, max(0.0, level[gain] - 0.1 * seed), goals=100)]


def test_a_sweep_figure_table_gives_the_mean_at_each_param_value(tmp_path):
    suite = sweep_suite(tmp_path, [SWEEP])
    figure = load_declarations(suite).figures[0]
    assert figure.sweep_param == "gain" and figure.metric.name == "final_eval_success"
    write_suite_logs(suite, tmp_path / "results", success_by_gain)
    header, rows = figure_table(figure, SuiteData(suite, ResultStore(tmp_path / "results")), np.random.default_rng(0))
    assert header == ("panel", "curve", "gain=1", "gain=4", "gain=16")
    dense = dict(zip(header, rows[0]))
    # gain 1: 0.3, 0.2, 0.1 over the seeds; gain 4: 1.0, 0.9, 0.8.
    assert dense["gain=1"].startswith("0.20 [0.10, 0.30] (n=3)") and dense["gain=4"].startswith("0.90 [")
    assert rows[1][2].startswith("0.00 [0.00, 0.00] (n=3)")


@pytest.mark.slow
def test_the_report_draws_sweeps_profiles_and_difference_plots(tmp_path):
    curves = {
        "id": "curves",
        "title": "Success",
        "x": "steps",
        "y": "eval_success",
        "panels": [{"curves": [{"label": "floor", "select": {"label": "floor"}}]}],
    }
    suite = sweep_suite(tmp_path, [SWEEP, curves])
    store = ResultStore(tmp_path / "results")
    write_suite_logs(suite, store.root, success_by_gain)
    out = tmp_path / "report"
    build_report([suite], store, out)
    for name in ("sweep.png", "sweep.pdf", "curves.png", "curves-profile.png", "claim-S1-differences.png"):
        assert (out / "figures" / name).stat().st_size > 1000, name
    assert not (out / "figures" / "sweep-profile.png").exists()  # a sweep's x already is the param
    markdown = (out / "index.md").read_text()
    assert "| panel | curve | gain=1 | gain=4 | gain=16 |" in markdown
    assert "final success IQM" in markdown and "![S1 per-seed differences](figures/claim-S1-differences.png)" in markdown
    # Dense reaches 0.9 at gain 4 on seeds 0-1 and never on seed 2; sparse at 16 on seed 0 only.
    assert "**S1** (t) — *dense needs less gain*" in markdown
    assert "better: 1 of 3 censored at 32; worse: 2 of 3 censored at 32" in markdown


@pytest.mark.slow
@pytest.mark.parametrize(
    "figure, message",
    [
        (
            {**SWEEP, "x": "params.learning_rate"},
            r"sweep\.yaml: figures\[0\]\.x \(panels\[0\]\.curves\[0\]\): 'params\.learning_rate' is not an axis .* \(no run has that param\)",
        ),
        (
            {**SWEEP, "panels": [{"curves": [{"label": "one gain", "select": {"label": "planner", "params.gain": 4.0}}]}]},
            r"figures\[0\]\.x \(panels\[0\]\.curves\[0\]\): 'params\.gain' is not an axis .* \(values found: 4\.0\)",
        ),
        (
            {**SWEEP, "x": "params.fail_how", "panels": [{"curves": [{"label": "f", "select": {"label": "floor"}}]}]},
            r"figures\[0\]\.x \(panels\[0\]\.curves\[0\]\): 'params\.fail_how' takes non-numeric values \('raise'\)",
        ),
        ({**SWEEP, "y": "param_to_reach"}, r"figures\[0\]: key 'y': .*param_to_reach needs param, of and level"),
        (
            {**SWEEP, "y": {"name": "param_to_reach", "param": "gain", "of": "final_eval_success", "level": 0.9}},
            r"figures\[0\]: .*y: param_to_reach is not a metric of one run",
        ),
        ({**SWEEP, "x": "episodes"}, r"figures\[0\]: key 'y': .*'final_eval_success' is not a curve quantity"),
        (
            {**SWEEP, "x": "params.gain", "y": "eval_success"},
            r"figures\[0\]: key 'y': .*a sweep figure's y is a per-run metric \(name: .*unknown metric 'eval_success' \(allowed: final_eval_success, ",
        ),
    ],
)
def test_sweep_figures_are_validated(tmp_path, figure, message):
    suite = sweep_suite(tmp_path, [figure])
    with pytest.raises(ReachbenchError, match=message):
        load_declarations(suite)


@pytest.mark.slow
def test_a_ragged_figure_says_so_in_its_caption(tmp_path):
    figures = [
        {
            "id": "ret",
            "title": "Return",
            "caption": "Mean over seeds.",
            "x": "episodes",
            "y": "return",
            "panels": [{"curves": [{"label": "floor", "select": {"label": "floor", "env.reward": "dense"}}]}],
        },
        {
            "id": "ret-sparse",
            "title": "Return",
            "x": "episodes",
            "y": "return",
            "panels": [{"curves": [{"label": "floor", "select": {"label": "floor", "env.reward": "sparse"}}]}],
        },
    ]
    suite = sweep_suite(tmp_path, figures)
    store = ResultStore(tmp_path / "results")

    def make(run):
        # Dense seeds end at 10, 20 and 30 episodes; sparse seeds all at 20.
        count = 10 * (run.config.seed + 1) if run.config.env.reward == "dense" else 20
        return [episode(i, "random", -50.0 + i, False, length=5) for i in range(count)], [evaluation(0, 0, 0.0)]

    write_suite_logs(suite, store.root, make)
    sections = build_sections([suite], store, tmp_path / "report")
    captions = {f.figure.id: f.caption for f in sections[0].figures}
    assert captions["ret"] == f"Mean over seeds. {RAGGED_NOTE}"
    assert captions["ret-sparse"] == ""


def test_a_panel_without_runs_says_so_instead_of_drawing_an_empty_axis(tmp_path, monkeypatch):
    figure = {
        "id": "ret",
        "title": "Return",
        "x": "episodes",
        "y": "return",
        "panels": [
            {"title": "dense", "curves": [{"label": "floor", "select": {"label": "floor", "env.reward": "dense"}}]},
            {"title": "sparse", "curves": [{"label": "floor", "select": {"label": "floor", "env.reward": "sparse"}}]},
        ],
    }
    suite = sweep_suite(tmp_path, [figure])
    store = ResultStore(tmp_path / "results")

    def make(run):  # the sparse runs are not done yet
        if run.config.env.reward == "sparse":
            return None
        return [episode(i, "random", -50.0 + i, False, length=5) for i in range(10)], [evaluation(0, 0, 0.0)]

    write_suite_logs(suite, store.root, make)
    saved = {}

    def keep_texts(fig, out_dir, name, formats=("png", "pdf")):
        saved[name] = {axis.get_title(): ([t.get_text() for t in axis.texts], len(axis.get_xticks())) for axis in fig.axes}
        return []

    monkeypatch.setattr(plots, "_save", keep_texts)
    build_sections([suite], store, tmp_path / "report")
    for name in ("ret", "ret-profile"):
        (dense_texts, dense_ticks), (sparse_texts, sparse_ticks) = saved[name]["dense"], saved[name]["sparse"]
        assert dense_texts == [] and dense_ticks > 0, name
        assert sparse_texts == ["no runs yet"] and sparse_ticks == 0, name


def test_a_long_legend_sits_below_the_x_label_and_inside_the_saved_image(tmp_path):
    """Seven long labels: the legend must neither cover the x label nor squash the axes, and
    the saved image must hold the legend and the title whole."""
    from PIL import Image

    fig, axis = plots.plt.subplots(figsize=(5.2, 4.0))
    fig.suptitle("a title that the crop must keep")
    for k in range(7):
        axis.plot([0, 1], [k, k + 1], label=f"a long curve label, variant {k} (missing 1/5 runs)")
    axis.set_xlabel("real env steps")
    plots._legend(axis)
    fig.tight_layout()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = axis.get_legend().get_window_extent(renderer)
    label = axis.xaxis.label.get_window_extent(renderer)
    assert legend.y1 < label.y0  # display coordinates grow upwards
    assert axis.get_window_extent(renderer).height > 0.6 * fig.bbox.height  # the axes keep their height
    legend_height_inches = legend.height / fig.dpi
    (png, _pdf) = plots._save(fig, tmp_path, "legend")
    width, height = Image.open(png).size
    # The image grew by the legend's height below the 4-inch figure (at 120 dpi), title kept.
    assert height >= (4.0 + 0.8 * legend_height_inches) * 120
