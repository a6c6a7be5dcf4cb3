"""Summary tables per figure. Curve figures: final success (mean and IQM), final
reachability, area under the success curve, steps to 90%, and the final training return of
the curve's episodes (its actor's, where it names one). Sweep figures: the metric's mean
and interval at each value of the swept param."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachbench.reports.claims import metric_values
from reachbench.reports.curves import sweep_curve
from reachbench.reports.data import SuiteData
from reachbench.reports.metrics import MetricSpec, reached_threshold
from reachbench.reports.report_spec import FigureSpec
from reachbench.reports.stats import Interval, iqm_interval, mean_interval

FINAL = MetricSpec(name="final_eval_success")
AUC = MetricSpec(name="eval_success_auc")
STEPS_TO_90 = MetricSpec(name="steps_to_success", threshold=0.9)
FINAL_REACHED = MetricSpec(name="final_eval_reached")

HEADER = (
    "panel",
    "curve",
    "seeds",
    "final success",
    "final success IQM",
    "final reached",
    "success AUC",
    "real steps to 90%",
    "reached 90%",
    "final return (last 10 episodes)",
)


@dataclass(frozen=True)
class SummaryRow:
    panel: str
    curve: str
    found: int
    expected: int
    final: Interval | None
    final_iqm: Interval | None
    final_reached: Interval | None
    auc: Interval | None
    steps_to_90: Interval | None
    reached: int
    final_return: Interval | None

    def _steps_to_90_cell(self, interval: str) -> str:
        """A run that never reached 90% enters the mean at its budget plus one evaluation
        period, so the mean is only a lower bound where some did not, and says nothing where none did."""
        if self.found and self.reached == 0:
            return "never"
        if self.reached < self.found:
            return f"{interval} ({self.found - self.reached} censored)"
        return interval

    def cells(self) -> tuple[str, ...]:
        fmt = lambda i, d=2: i.fmt(d) if i is not None else "n/a"  # noqa: E731
        return (
            self.panel,
            self.curve,
            f"{self.found}/{self.expected}",
            fmt(self.final),
            fmt(self.final_iqm),
            fmt(self.final_reached),
            fmt(self.auc),
            self._steps_to_90_cell(fmt(self.steps_to_90, 0)),
            f"{self.reached}/{self.found}",
            fmt(self.final_return, 1),
        )


def summarize_figure(figure: FigureSpec, data: SuiteData, rng: np.random.Generator) -> list[SummaryRow]:
    rows = []
    for panel in figure.panels:
        for curve in panel.curves:
            selected = data.select(curve.select)
            finals, reached_rates, aucs, steps = (metric_values(selected, m) for m in (FINAL, FINAL_REACHED, AUC, STEPS_TO_90))
            returns = metric_values(selected, MetricSpec(name="final_return", last=10, actor=curve.actor))
            reached = sum(1 for r in selected.found if r.data is not None and reached_threshold(r.data, STEPS_TO_90))
            interval = lambda v: mean_interval(v, rng) if len(v) else None  # noqa: E731
            rows.append(
                SummaryRow(
                    panel.title,
                    curve.label,
                    len(selected.found),
                    selected.expected,
                    interval(finals),
                    iqm_interval(finals, rng) if len(finals) else None,
                    interval(reached_rates),
                    interval(aucs),
                    interval(steps),
                    reached,
                    interval(returns),
                )
            )
    return rows


def sweep_table(figure: FigureSpec, data: SuiteData, rng: np.random.Generator) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """(header, rows): per curve, the metric's mean [95% CI] (seeds) at each swept value."""
    curves = [
        (panel.title, curve.label, sweep_curve(data.select(curve.select).found, figure, rng))
        for panel in figure.panels
        for curve in panel.curves
    ]
    values = sorted({float(x) for _, _, sweep in curves if sweep is not None for x in sweep.x})
    header = ("panel", "curve", *(f"{figure.sweep_param}={x:g}" for x in values))
    rows = []
    for panel, label, sweep in curves:
        cells = (
            {
                float(x): f"{Interval(m, lo, hi).fmt()} (n={n})"
                for x, m, lo, hi, n in zip(*(sweep.x, sweep.mean, sweep.low, sweep.high, sweep.seeds))
            }
            if sweep is not None
            else {}
        )
        rows.append((panel, label, *(cells.get(x, "n/a") for x in values)))
    return header, rows


def figure_table(figure: FigureSpec, data: SuiteData, rng: np.random.Generator) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """The figure's table as (header, rows of cells), whichever kind of figure it is."""
    if figure.sweep_param is not None:
        return sweep_table(figure, data, rng)
    return HEADER, [row.cells() for row in summarize_figure(figure, data, rng)]
