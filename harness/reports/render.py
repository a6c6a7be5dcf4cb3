"""Drawing a declared figure with matplotlib: one subplot per panel, mean +- 95% band per curve."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from harness.reports.curves import aggregate, run_curve  # noqa: E402
from harness.reports.data import SuiteData  # noqa: E402
from harness.reports.spec import FigureSpec  # noqa: E402

X_LABELS = {"episodes": "training episodes", "steps": "real env steps"}
Y_LABELS = {
    "return": "episode return",
    "success": "episode success",
    "eval_success": "evaluation success rate",
    "eval_return": "evaluation return",
}


def render_figure(figure: FigureSpec, data: SuiteData, out_dir: Path, rng: np.random.Generator) -> list[Path]:
    """Write `<id>.png` and `<id>.pdf`; curves with missing runs say so in the legend."""
    panels = len(figure.panels)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.0), squeeze=False, sharey=True)
    for axis, panel in zip(axes[0], figure.panels):
        for curve in panel.curves:
            selected = data.select(curve.select)
            series = [run_curve(r.data, figure, curve) for r in selected.found if r.data is not None]
            result = aggregate(series, rng)
            note = f" (n={len(selected.found)})"
            if selected.missing:
                note = f" (missing {len(selected.missing)}/{selected.expected} runs)"
            if result is None:
                axis.plot([], [], linestyle="--", label=f"{curve.label} — no runs yet")
                continue
            (line,) = axis.plot(result.x, result.mean, label=curve.label + note, linewidth=1.6)
            axis.fill_between(result.x, result.low, result.high, color=line.get_color(), alpha=0.2, linewidth=0)
        axis.set_title(panel.title, fontsize=11)
        axis.set_xlabel(X_LABELS[figure.x])
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, loc="best")
    axes[0][0].set_ylabel(Y_LABELS[figure.y])
    if figure.y in ("success", "eval_success"):
        axes[0][0].set_ylim(-0.03, 1.03)
    # A one-panel figure is narrow: wrap the title rather than cut it off.
    fig.suptitle(textwrap.fill(figure.title, width=58 * panels), fontsize=12)
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{figure.id}.png", out_dir / f"{figure.id}.pdf"]
    for path in paths:
        fig.savefig(path, dpi=120)
    plt.close(fig)
    return paths
