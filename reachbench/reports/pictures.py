"""Pictures of the behaviour behind a figure: per curve, the final policy of its lowest seed
reaching the first evaluation goals (`reachbench.render`). Every figure's runs are rendered in
one call, so the rendering process starts once per report."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from reachbench.core.errors import ReachbenchError
from reachbench.render import Rendering, render_runs
from reachbench.reports.data import LoadedRun, SuiteData
from reachbench.reports.report_spec import FigureSpec
from reachbench.store.results_dir import ResultStore

# Frames per episode the animations aim at: a 100-step episode every 2 steps made ~0.5 MB
# GIFs, and the HTML carries one per run shown.
FRAMES_PER_EPISODE = 25
MIN_STRIDE = 2


def animation_stride(horizons: list[int]) -> int:
    """Env steps between animation frames, so the longest episode has about FRAMES_PER_EPISODE."""
    return max([MIN_STRIDE, *(math.ceil(h / FRAMES_PER_EPISODE) for h in horizons)])


@dataclass(frozen=True)
class CurvePicture:
    panel: str
    curve: str
    run: LoadedRun | None  # the curve's done run of lowest seed; None when it has none
    rendering: Rendering | None
    reason: str = ""  # why there is no rendering

    @property
    def caption(self) -> str:
        name = " / ".join(part for part in (self.panel, self.curve) if part)
        if self.run is None:
            return name
        return f"{name}: seed {self.run.run.config.seed} ({self.run.run.run_id})"


def chosen_runs(figure: FigureSpec, data: SuiteData) -> list[tuple[str, str, LoadedRun | None]]:
    """(panel, curve, the curve's done run of lowest seed or None), in the figure's order."""
    chosen = []
    for panel in figure.panels:
        for curve in panel.curves:
            found = data.select(curve.select).found
            lowest = min(found, key=lambda r: r.run.config.seed) if found else None
            chosen.append((panel.title, curve.label, lowest))
    return chosen


def render_pictures(figures: list[tuple[FigureSpec, SuiteData]], store: ResultStore, out_dir: Path) -> list[list[CurvePicture]]:
    """Per figure (in the given order), one picture or the reason for none per curve; images go to `out_dir`."""
    chosen = [chosen_runs(figure, data) for figure, data in figures]
    runs = {run.run.run_id: run for picks in chosen for _, _, run in picks if run is not None}
    run_ids = sorted(runs)
    stride = animation_stride([runs[r].run.config.env.horizon for r in run_ids])
    results: dict[str, Rendering | str] = {}
    try:
        for run_id, result in zip(run_ids, render_runs([store.log(r) for r in run_ids], out_dir, stride=stride)):
            results[run_id] = result if isinstance(result, Rendering) else result.reason
    except ReachbenchError as error:  # no OpenGL, say: the report goes on without pictures
        results = {run_id: str(error) for run_id in run_ids}
    return [[_picture(panel, curve, run, results) for panel, curve, run in picks] for picks in chosen]


def _picture(panel: str, curve: str, run: LoadedRun | None, results: dict[str, Rendering | str]) -> CurvePicture:
    if run is None:
        return CurvePicture(panel, curve, None, None, "no finished run")
    result = results[run.run.run_id]
    if isinstance(result, Rendering):
        return CurvePicture(panel, curve, run, result)
    return CurvePicture(panel, curve, run, None, result)
