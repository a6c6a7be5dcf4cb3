"""What a figure's runs are: per curve, its params where they differ from the algorithm's
defaults, its run logs by relative path, and whether its runs come from one harness commit
and one version of each algorithm."""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from reachbench.core.algorithm_registry import load_algorithm
from reachbench.core.errors import ReachbenchError
from reachbench.reports.data import LoadedRun, SuiteData
from reachbench.reports.report_spec import FigureSpec
from reachbench.store.results_dir import ResultStore


@cache
def _defaults(algorithm: str) -> tuple[tuple[str, Any], ...] | None:
    try:
        config = load_algorithm(algorithm).Config()
    except (ReachbenchError, ValueError):  # a broken plugin, or a config without defaults for everything
        return None
    return tuple(sorted(config.model_dump(mode="json").items()))


def algorithm_defaults(algorithm: str) -> dict[str, Any] | None:
    """The algorithm's config with nothing set, as a run log stores params (JSON values);
    None when the algorithm does not load or its config has required fields."""
    defaults = _defaults(algorithm)
    return dict(defaults) if defaults is not None else None


def non_default_params(algorithm: str, params: dict[str, Any]) -> dict[str, Any]:
    """The params that differ from the algorithm's defaults (all of them when the defaults are unknown)."""
    defaults = algorithm_defaults(algorithm)
    if defaults is None:
        return dict(params)
    return {k: v for k, v in params.items() if k not in defaults or defaults[k] != v}


def _format_value(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class CurveRuns:
    panel: str
    curve: str
    algorithms: tuple[str, ...]
    envs: tuple[str, ...]
    changed: dict[str, tuple[str, ...]]  # param -> its distinct non-default values over the curve's runs
    found: list[LoadedRun]
    missing: int

    def params_cell(self) -> str:
        if not self.changed:
            return "defaults"
        return "; ".join(f"{k}={'/'.join(v)}" for k, v in sorted(self.changed.items()))


def curve_runs(figure: FigureSpec, data: SuiteData) -> list[CurveRuns]:
    """One entry per curve of `figure`, in the figure's order."""
    entries = []
    for panel in figure.panels:
        for curve in panel.curves:
            selected = data.select(curve.select)
            runs = [r.run for r in selected.found] + selected.missing
            changed: dict[str, set[str]] = {}
            for run in runs:
                for key, value in non_default_params(run.config.algorithm, run.config.params).items():
                    changed.setdefault(key, set()).add(_format_value(value))
            entries.append(
                CurveRuns(
                    panel=panel.title,
                    curve=curve.label,
                    algorithms=tuple(sorted({r.config.algorithm for r in runs})),
                    envs=tuple(sorted({r.config.env.label() for r in runs})),
                    changed={k: tuple(sorted(v)) for k, v in changed.items()},
                    found=sorted(selected.found, key=lambda r: r.run.config.seed),
                    missing=len(selected.missing),
                )
            )
    return entries


def relative_href(path: Path, link_from: Path) -> str:
    """`path` relative to the directory `link_from`, with forward slashes (for both pages)."""
    return Path(os.path.relpath(path.resolve(), link_from.resolve())).as_posix()


def log_link(store: ResultStore, run_id: str, out_dir: Path) -> str:
    """The run's MCAP file relative to the report directory."""
    return relative_href(store.log(run_id), out_dir)


def _algorithm_version(run: LoadedRun) -> str | None:
    source = run.provenance.get("algorithm_source") or {}
    if not source:
        return None
    return f"{source.get('distribution', 'unknown')} {source.get('version', 'unknown')}"


def _count(values: Counter[str]) -> str:
    return ", ".join(f"{value} ({n} run{'s' if n > 1 else ''})" for value, n in sorted(values.items()))


def mixed_provenance_note(runs: list[LoadedRun]) -> str:
    """A sentence when `runs` come from more than one harness commit or more than one version
    of an algorithm; empty when they agree (runs without provenance, like synthetic logs, say nothing)."""
    commits = Counter(str(r.provenance["git_commit"]) for r in runs if r.provenance.get("git_commit"))
    notes = []
    if len(commits) > 1:
        notes.append(f"{len(commits)} harness commits: {_count(commits)}")
    versions: dict[str, Counter[str]] = {}
    for run in runs:
        version = _algorithm_version(run)
        if version is not None:
            versions.setdefault(run.run.config.algorithm, Counter())[version] += 1
    for algorithm, counts in sorted(versions.items()):
        if len(counts) > 1:
            notes.append(f"{len(counts)} versions of {algorithm}: {_count(counts)}")
    if not notes:
        return ""
    return "Mixed provenance: this figure's runs come from " + "; ".join(notes) + "."
