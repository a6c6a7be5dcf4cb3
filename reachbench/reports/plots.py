"""Drawing with matplotlib: a declared figure (one subplot per panel: mean +- 95% band per
curve, or a sweep's mean and interval per param value), its performance profile, and a
claim's per-seed differences."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.transforms import offset_copy  # noqa: E402

from reachbench.reports.claims import ClaimResult, metric_values  # noqa: E402
from reachbench.reports.curves import aggregate, run_curve, sweep_curve  # noqa: E402
from reachbench.reports.data import Selected, SuiteData  # noqa: E402
from reachbench.reports.inference import t_interval  # noqa: E402
from reachbench.reports.report_spec import CurveSpec, FigureSpec  # noqa: E402
from reachbench.reports.stats import performance_profile_ci  # noqa: E402
from reachbench.reports.tables import FINAL  # noqa: E402

X_LABELS = {"episodes": "training episodes", "steps": "real env steps"}
Y_LABELS = {
    "return": "episode return",
    "success": "episode success",
    "eval_success": "evaluation success rate",
    "eval_return": "evaluation return",
    "eval_reached": "evaluation reachability (goal reached at some step)",
}
RATE_Y = ("success", "eval_success", "eval_reached")
RAGGED_NOTE = "Dashed: fewer than all seeds remain there (mean of the survivors, no band)."
PROFILE_TAUS = np.linspace(0.0, 1.0, 101)


def _legend_note(selected: Selected, drawn: int) -> str:
    if selected.missing:
        return f" (missing {len(selected.missing)}/{selected.expected} runs)"
    if drawn < len(selected.found):
        return f" (n={drawn}; {len(selected.found) - drawn} without this quantity)"
    return f" (n={drawn})"


def _draw_curve(axis: Axes, figure: FigureSpec, curve: CurveSpec, data: SuiteData, rng: np.random.Generator) -> tuple[bool, bool]:
    """Draw one curve; returns whether it has data and whether part of it is ragged (drawn dashed)."""
    selected = data.select(curve.select)
    series = [run_curve(r.data, figure, curve) for r in selected.found if r.data is not None]
    result = aggregate(series, rng)
    if result is None:
        axis.plot([], [], linestyle="--", label=f"{curve.label} — no runs yet")
        return False, False
    label = curve.label + _legend_note(selected, result.seeds)
    solid = np.where(result.complete, result.mean, np.nan)
    (line,) = axis.plot(result.x, solid, label=label, linewidth=1.6)
    axis.fill_between(result.x, result.low, result.high, color=line.get_color(), alpha=0.2, linewidth=0)
    if result.ragged:
        # Overlap one point on each side so the dashed stretch joins the solid line.
        partial = ~result.complete
        dashed = partial | np.concatenate([partial[1:], [False]]) | np.concatenate([[False], partial[:-1]])
        axis.plot(result.x, np.where(dashed, result.mean, np.nan), linestyle="--", linewidth=1.0, color=line.get_color())
    return True, result.ragged


def _draw_sweep(axis: Axes, figure: FigureSpec, curve: CurveSpec, data: SuiteData, rng: np.random.Generator) -> bool:
    """Draw one sweep curve; returns whether it has data."""
    selected = data.select(curve.select)
    result = sweep_curve(selected.found, figure, rng)
    if result is None:
        axis.plot([], [], linestyle="--", label=f"{curve.label} — no runs yet")
        return False
    note = (
        f" (missing {len(selected.missing)}/{selected.expected} runs)" if selected.missing else f" (n={int(result.seeds.max())})"
    )
    errors = np.vstack([result.mean - result.low, result.high - result.mean])
    axis.errorbar(
        result.x, result.mean, yerr=errors, marker="o", markersize=4, capsize=3, linewidth=1.4, label=curve.label + note
    )
    return True


def _mark_empty(axis: Axes) -> None:
    """A panel none of whose curves has a run yet says so, instead of showing an axis around
    nothing (matplotlib's default range of an empty axis looks like data near zero)."""
    axis.text(0.5, 0.5, "no runs yet", transform=axis.transAxes, ha="center", va="center", fontsize=11, color="#777")
    axis.set_xticks([])


#: Points between the axes' bottom edge and a legend below it: room for the tick labels and the x label.
LEGEND_GAP_POINTS = 36


def _legend(axis: Axes) -> None:
    """Below the axes: a legend inside them covers curves (labels here are long: variant
    names, missing-run counts). It sits a fixed distance under the x label and stays out of
    the layout, so a long legend neither squashes the axes nor covers the label; the saved
    image grows to hold it."""
    below = offset_copy(axis.transAxes, fig=axis.figure, y=-LEGEND_GAP_POINTS, units="points")
    legend = axis.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=below, frameon=False)
    legend.set_in_layout(False)


def _save(fig: Figure, out_dir: Path, name: str, formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    fig.tight_layout()
    # The legends below the axes stay out of the layout (`_legend`), so the tight crop is told of them.
    cropped = fig.get_default_bbox_extra_artists() + [legend for axis in fig.axes if (legend := axis.get_legend()) is not None]
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.{suffix}" for suffix in formats]
    for path in paths:
        # No creation date in a PDF: the same logs give the same bytes (a committed report diffs clean).
        metadata = {"CreationDate": None} if path.suffix == ".pdf" else None
        fig.savefig(path, dpi=120, bbox_inches="tight", bbox_extra_artists=cropped, metadata=metadata)
    plt.close(fig)
    return paths


def _panels(figure: FigureSpec) -> tuple[Figure, list[Axes]]:
    panels = len(figure.panels)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.0), squeeze=False, sharey=True)
    # A one-panel figure is narrow: wrap the title rather than cut it off.
    fig.suptitle(textwrap.fill(figure.title, width=58 * panels), fontsize=12)
    return fig, list(axes[0])


def render_figure(figure: FigureSpec, data: SuiteData, out_dir: Path, rng: np.random.Generator) -> tuple[list[Path], bool]:
    """Write `<id>.png` and `<id>.pdf`; curves with missing runs say so in the legend.
    Returns the paths and whether some curve has a ragged stretch (for the caption)."""
    fig, axes = _panels(figure)
    ragged = False
    for axis, panel in zip(axes, figure.panels):
        drawn = False
        for curve in panel.curves:
            if figure.sweep_param is not None:
                drawn = _draw_sweep(axis, figure, curve, data, rng) or drawn
            else:
                has_data, curve_ragged = _draw_curve(axis, figure, curve, data, rng)
                drawn, ragged = drawn or has_data, ragged or curve_ragged
        axis.set_title(panel.title, fontsize=11)
        axis.set_xlabel(figure.x if figure.sweep_param is not None else X_LABELS[figure.x])
        axis.set_xscale(figure.xscale)
        axis.grid(alpha=0.3)
        _legend(axis)
        if not drawn:
            _mark_empty(axis)
    if figure.sweep_param is not None:
        axes[0].set_ylabel(figure.metric.describe())
    else:
        axes[0].set_ylabel(Y_LABELS[str(figure.y)])
        if figure.y in RATE_Y:
            axes[0].set_ylim(-0.03, 1.03)
    return _save(fig, out_dir, figure.id), ragged


def render_profile(figure: FigureSpec, data: SuiteData, out_dir: Path, rng: np.random.Generator) -> list[Path]:
    """`<id>-profile.png`: per panel and curve, the fraction of runs whose final
    evaluation success is above each level tau (rliable's performance profile), with a
    95% bootstrap band over runs."""
    fig, axes = _panels(figure)
    fig.suptitle(textwrap.fill(f"Performance profile: {figure.title}", width=58 * len(figure.panels)), fontsize=11)
    for axis, panel in zip(axes, figure.panels):
        drawn = False
        for curve in panel.curves:
            finals = metric_values(data.select(curve.select), FINAL)
            if not len(finals):
                axis.plot([], [], linestyle="--", label=f"{curve.label} — no runs yet")
                continue
            drawn = True
            profile, low, high = performance_profile_ci(finals, PROFILE_TAUS, rng)
            (line,) = axis.step(PROFILE_TAUS, profile, where="post", label=f"{curve.label} (n={len(finals)})")
            axis.fill_between(PROFILE_TAUS, low, high, step="post", color=line.get_color(), alpha=0.15, linewidth=0)
        axis.set_title(panel.title, fontsize=11)
        axis.set_xlabel("final evaluation success level tau")
        axis.set_ylim(-0.03, 1.03)
        axis.grid(alpha=0.3)
        _legend(axis)
        if not drawn:
            _mark_empty(axis)
    axes[0].set_ylabel("fraction of runs with final success > tau")
    return _save(fig, out_dir, f"{figure.id}-profile", formats=("png",))


def render_differences(result: ClaimResult, out_dir: Path) -> list[Path]:
    """`claim-<id>-differences.png`: one row per check, each seed's oriented difference beyond
    the claim's bound or margin (a dot: right of 0 leans holds) with the mean and its 95% t
    interval; primary checks in bold. Nothing when no check has per-seed differences."""
    rows = [(k, check) for k, check in enumerate(result.checks) if len(check.differences)]
    if not rows:
        return []
    fig, axis = plt.subplots(figsize=(7.5, 0.9 + 0.6 * len(rows)))
    colours = {"holds": "#1a7f37", "fails": "#c62828"}
    for position, (k, check) in enumerate(rows):
        colour = colours.get(check.verdict, "#9a6700")
        values = check.differences
        axis.scatter(values, np.full(len(values), position), s=18, color=colour, alpha=0.6, zorder=3)
        mean = float(np.mean(values))
        if len(values) > 1:
            half = mean - t_interval(values).low
            axis.errorbar([mean], [position - 0.22], xerr=[[half], [half]], marker="D", markersize=4, capsize=4, color=colour)
        role = "primary" if check.primary else "secondary"
        label = f"check {k + 1} ({role}): one-sided p {check.p_holds:.3g}, {check.lean_holds} lean holds, {check.lean_fails} lean fails"
        axis.annotate(
            label,
            (0.0, position),
            xycoords=("axes fraction", "data"),
            xytext=(4, 7),
            textcoords="offset points",
            fontsize=8,
            fontweight="bold" if check.primary else "normal",
        )
    axis.axvline(0.0, color="#555", linestyle=":", linewidth=1)
    axis.set_ylim(-0.7, len(rows) - 0.3)
    axis.set_yticks([])
    axis.invert_yaxis()
    axis.set_xlabel("per seed: oriented difference beyond the bound or margin (> 0 leans holds)")
    axis.set_title(
        f"{result.claim.id}: {result.verdict} (adjusted p {result.p_value:.3g}, family of {result.family_size})", fontsize=10
    )
    return _save(fig, out_dir, f"claim-{result.claim.id}-differences", formats=("png",))
