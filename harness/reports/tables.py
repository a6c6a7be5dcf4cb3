"""Summary tables per figure: final success, area under the success curve, steps to 90%,
and the final training return of the curve's episodes (its actor's, where it names one)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.reports.claims import metric_values
from harness.reports.data import SuiteData
from harness.reports.metrics import MetricSpec
from harness.reports.spec import FigureSpec
from harness.reports.stats import Interval, mean_interval

FINAL = MetricSpec(name="final_eval_success")
AUC = MetricSpec(name="eval_success_auc")
STEPS_TO_90 = MetricSpec(name="steps_to_success", threshold=0.9)

HEADER = ("panel", "curve", "seeds", "final success", "success AUC", "real steps to 90%", "reached 90%",
          "final return (last 10 episodes)")


@dataclass(frozen=True)
class SummaryRow:
    panel: str
    curve: str
    found: int
    expected: int
    final: Interval | None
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
            finals, aucs, steps = (metric_values(selected, m) for m in (FINAL, AUC, STEPS_TO_90))
            returns = metric_values(selected, MetricSpec(name="final_return", last=10, actor=curve.actor))
            reached = sum(
                1 for r in selected.found
                if r.data is not None and (r.data.evaluations["success_rate"] >= 0.9).any()
            )
            interval = lambda v: mean_interval(v, rng) if len(v) else None  # noqa: E731
            rows.append(
                SummaryRow(panel.title, curve.label, len(selected.found), selected.expected,
                           interval(finals), interval(aucs), interval(steps), reached, interval(returns))
            )
    return rows
