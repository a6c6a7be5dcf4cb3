"""A figure's numbers as CSV files, for whoever wants to redo a plot or a test elsewhere:
`<id>-seeds.csv`, one row per run of each curve with every per-run metric of the figure's
table, and `<id>-curves.csv`, every run's curve in long format; and the report's log
manifest, `logs.csv`: every run with its seed, commit and its log's sha256, which names the
exact file the report was made from (a rerun's log differs, if only in its wall times)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from reachbench.core.digest import file_sha256
from reachbench.reports.curves import run_curve
from reachbench.reports.data import SuiteData
from reachbench.reports.metrics import MetricSpec, compute_metric, is_censored
from reachbench.reports.report_spec import FigureSpec
from reachbench.reports.tables import AUC, FINAL, FINAL_REACHED, STEPS_TO_90
from reachbench.store.results_dir import ResultStore

CURVE_COLUMNS = ("figure", "panel", "curve", "seed", "run_id", "x", "y")
RUN_COLUMNS = ("figure", "panel", "curve", "run_id", "seed", "status")


CENSORED = "steps_to_success_0.9_censored"


def table_metrics(figure: FigureSpec, actor: str | None) -> dict[str, MetricSpec]:
    """The per-run metrics behind the figure's table, by CSV column name. A run that never
    reached 90% has its budget plus one evaluation period as steps to 90% (the table's
    lower bound); the CENSORED column says which runs those are."""
    if figure.sweep_param is not None:
        return {figure.metric.name: figure.metric}
    return {
        "final_eval_success": FINAL,
        "final_eval_reached": FINAL_REACHED,
        "eval_success_auc": AUC,
        "steps_to_success_0.9": STEPS_TO_90,
        "final_return_last_10": MetricSpec(name="final_return", last=10, actor=actor),
    }


def _cell(value: float) -> str:
    """Empty where the run has no value (NaN), else the number as Python prints it (round-trips)."""
    return "" if math.isnan(value) else repr(float(value))


def _swept(figure: FigureSpec, params: dict[str, object]) -> list[str]:
    return [repr(params[figure.sweep_param])] if figure.sweep_param is not None else []


def write_seed_table(figure: FigureSpec, data: SuiteData, path: Path) -> Path:
    """One row per run of each curve: done runs with their metrics, missing runs with empty cells."""
    sweep = [f"params.{figure.sweep_param}"] if figure.sweep_param is not None else []
    metric_names = list(table_metrics(figure, None))
    censored = [CENSORED] if figure.sweep_param is None else []
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow([*RUN_COLUMNS, *sweep, *metric_names, *censored])
        for panel in figure.panels:
            for curve in panel.curves:
                metrics = table_metrics(figure, curve.actor)
                selected = data.select(curve.select)
                for run in sorted(selected.found, key=lambda r: r.run.config.seed):
                    assert run.data is not None
                    swept = _swept(figure, run.run.config.params)
                    values = [_cell(compute_metric(run.data, m)) for m in metrics.values()]
                    flags = [str(is_censored(run.data, STEPS_TO_90))] if censored else []
                    writer.writerow(
                        [
                            figure.id,
                            panel.title,
                            curve.label,
                            run.run.run_id,
                            run.run.config.seed,
                            "done",
                            *swept,
                            *values,
                            *flags,
                        ]
                    )
                for missing in sorted(selected.missing, key=lambda r: r.config.seed):
                    swept = _swept(figure, missing.config.params)
                    writer.writerow(
                        [
                            figure.id,
                            panel.title,
                            curve.label,
                            missing.run_id,
                            missing.config.seed,
                            "missing",
                            *swept,
                            *[""] * (len(metrics) + len(censored)),
                        ]
                    )
    return path


def write_curves(figure: FigureSpec, data: SuiteData, path: Path) -> Path:
    """Every done run's curve as the figure draws it before averaging over seeds: (x, y) per
    point; for a sweep figure, x is the run's value of the swept param and y its metric."""
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(CURVE_COLUMNS)
        for panel in figure.panels:
            for curve in panel.curves:
                for run in sorted(data.select(curve.select).found, key=lambda r: r.run.config.seed):
                    assert run.data is not None
                    key = [figure.id, panel.title, curve.label, run.run.config.seed, run.run.run_id]
                    if figure.sweep_param is not None:
                        points = [(float(run.run.config.params[figure.sweep_param]), compute_metric(run.data, figure.metric))]
                    else:
                        points = list(zip(*run_curve(run.data, figure, curve)))
                    for x, y in points:
                        writer.writerow([*key, _cell(x), _cell(y)])
    return path


def write_figure_csvs(figure: FigureSpec, data: SuiteData, out_dir: Path) -> list[Path]:
    """`out_dir/<id>-seeds.csv` and `out_dir/<id>-curves.csv`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        write_seed_table(figure, data, out_dir / f"{figure.id}-seeds.csv"),
        write_curves(figure, data, out_dir / f"{figure.id}-curves.csv"),
    ]


LOG_COLUMNS = (
    "run_id",
    "suites",
    "run",
    "algorithm",
    "env",
    "seed",
    "status",
    "git_commit",
    "sha256",
    "bytes",
    "wall_seconds",
    "cpu",
)


def write_log_manifest(suites: list[SuiteData], store: ResultStore, path: Path) -> Path:
    """One row per run of the suites (a run shared by suites once, naming them all): done runs
    with their log's git commit, sha256, size, the run's wall time and its CPU (where the log
    records them; a seeded run repeats bit for bit only on the same CPU), missing runs with
    empty cells."""
    rows: dict[str, list] = {}
    for data in suites:
        for loaded in data.runs:
            run = loaded.run
            if run.run_id in rows:
                rows[run.run_id][1] += f" {data.suite.name}"
                continue
            log = store.log(run.run_id)
            done = loaded.data is not None
            rows[run.run_id] = [
                run.run_id,
                data.suite.name,
                run.title,
                run.config.algorithm,
                run.config.env.label(),
                run.config.seed,
                "done" if done else "missing",
                loaded.provenance.get("git_commit", "") if done else "",
                file_sha256(log) if done else "",
                log.stat().st_size if done else "",
                "" if loaded.wall_seconds is None else f"{loaded.wall_seconds:.1f}",
                loaded.provenance.get("cpu", {}).get("model", "") if done else "",
            ]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(LOG_COLUMNS)
        writer.writerows(rows.values())
    return path
