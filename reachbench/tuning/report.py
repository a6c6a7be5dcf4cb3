"""`reachbench tune-report`: best params with per-seed scores, the optimization history,
parameter importances and slices as PNG, and a ready-to-run suite snippet."""

from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import optuna  # noqa: E402
import yaml  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from reachbench.core.algorithm_registry import load_algorithm  # noqa: E402
from reachbench.core.errors import ReachbenchError  # noqa: E402
from reachbench.tuning.study_spec import Study, decode_choice  # noqa: E402


def best_params(study: Study, optuna_study: optuna.Study) -> dict:
    trial = optuna_study.best_trial
    return {name: decode_choice(study.file.search[name], value) for name, value in trial.params.items()}


def fresh_seeds(tuning_seeds: list[int]) -> list[int]:
    """As many seeds as tuning used, none of them: the best params were selected on the
    tuning seeds, so their scores there are biased upwards (the winner's curse)."""
    start = max(tuning_seeds) + 1
    return list(range(start, start + len(tuning_seeds)))


def suite_snippet(study: Study, params: dict) -> str:
    """A suite comparing the tuned params with the base ones on fresh seeds, with a figure
    and a claim for `reachbench report`; the tuned entry alone when tuning found the base
    config itself (a suite may not define one run under two labels)."""
    base = study.file.base
    tuned_params = {**base.params, **params}
    config = load_algorithm(base.algorithm).Config
    tuned_label, base_label = f"{base.algorithm}-tuned", f"{base.algorithm}-base"
    algorithms = [{"name": base.algorithm, "label": tuned_label, "params": tuned_params}]
    seeds = fresh_seeds(list(study.file.seeds))
    suite: dict = {
        "name": f"{study.name}-best",
        "description": f"Best params of study {study.name} (objective {study.file.objective.describe()}) "
        f"against the base params, on seeds {seeds}, which tuning did not see.",
        "algorithms": algorithms,
        "env": dict(base.env),
        "seeds": seeds,
        "budget": base.budget.model_dump(exclude_none=True),
        "evaluation": base.evaluation.model_dump(),
    }
    if config.model_validate(tuned_params) != config.model_validate(dict(base.params)):
        algorithms.append({"name": base.algorithm, "label": base_label, "params": dict(base.params)})
        figure_id = f"{study.name}-best"
        suite["figures"] = [
            {
                "id": figure_id,
                "title": f"{study.name}: tuned vs base params on fresh seeds",
                "x": "steps",
                "y": "eval_success",
                "panels": [
                    {
                        "curves": [
                            {"label": "tuned", "select": {"label": tuned_label}},
                            {"label": "base", "select": {"label": base_label}},
                        ]
                    }
                ],
            }
        ]
        suite["claims"] = [
            {
                "id": "tuned-beats-base",
                "section": f"study {study.name}",
                "text": f"The tuned params beat the base params on {study.file.objective.describe()} on fresh seeds.",
                "figure": figure_id,
                "checks": [
                    {
                        "metric": study.file.objective.model_dump(exclude_defaults=True) | {"name": study.file.objective.name},
                        "better": {"label": tuned_label},
                        "worse": {"label": base_label},
                    }
                ],
            }
        ]
    return yaml.safe_dump(suite, sort_keys=False)


def _save(axes: object, path: Path) -> Path:
    figure = axes.figure if hasattr(axes, "figure") else axes[0].figure  # type: ignore[index,union-attr]
    figure.set_size_inches(7, 4.5)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def write_tune_report(study: Study, optuna_study: optuna.Study, out_dir: Path) -> list[Path]:
    complete = optuna_study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        raise ReachbenchError(f"study '{study.name}' has no completed trial yet")
    out_dir.mkdir(parents=True, exist_ok=True)
    from optuna.visualization import matplotlib as ovm

    written = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna marks its matplotlib plots experimental
        written.append(_save(ovm.plot_optimization_history(optuna_study), out_dir / "history.png"))
        written.append(_save(ovm.plot_slice(optuna_study), out_dir / "slices.png"))
        if len(complete) >= 2 and len(study.file.search) >= 2:
            written.append(_save(ovm.plot_param_importances(optuna_study), out_dir / "importances.png"))
    best = optuna_study.best_trial
    params = best_params(study, optuna_study)
    snippet = out_dir / "best_suite.yaml"
    snippet.write_text(suite_snippet(study, params))
    written.append(snippet)
    counts = {
        s.name.lower(): len(optuna_study.get_trials(deepcopy=False, states=(s,)))
        for s in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL, TrialState.RUNNING)
    }
    lines = [
        f"# Study `{study.name}`",
        "",
        f"Objective: {study.file.objective.describe()} ({optuna_study.direction.name.lower()}), "
        f"mean over seeds {study.file.seeds}. Trials: " + ", ".join(f"{n} {k}" for k, n in counts.items()) + ".",
        "",
        f"Best trial #{best.number}: value {best.value:.4g}",
        "",
        "| param | value |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in params.items()],
        "",
        "| seed | score | run id |",
        "|---|---|---|",
        *[
            f"| {seed} | {score:.4g} | {best.user_attrs.get('run_ids', {}).get(seed, '')} |"
            for seed, score in best.user_attrs.get("seed_scores", {}).items()
        ],
        "",
        *[f"![{p.stem}]({p.name})" for p in written if p.suffix == ".png"],
        "",
        f"Ready-to-run suite: [{snippet.name}]({snippet.name}) (`reachbench run {out_dir / snippet.name}`).",
    ]
    summary = out_dir / "index.md"
    summary.write_text("\n".join(lines) + "\n")
    return [summary, *written]
