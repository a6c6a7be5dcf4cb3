"""`reachbench tune` and `reachbench tune-report`: optuna studies over suite runs."""

from __future__ import annotations

import argparse
from pathlib import Path

from reachbench.cli.common import add_results_flag
from reachbench.core.errors import ReachbenchError


def _storage(args: argparse.Namespace, study) -> str:  # type: ignore[no-untyped-def]
    from reachbench.tuning.optimize import default_storage

    return args.storage or default_storage(study, Path(args.results))


def cmd_tune(args: argparse.Namespace) -> int:
    from optuna.trial import TrialState

    from reachbench.tuning.optimize import tune
    from reachbench.tuning.study_spec import load_study

    if args.trials <= 0 or args.workers <= 0:
        raise ReachbenchError(f"tune: --trials and --workers must be positive (got {args.trials}, {args.workers})")
    study = load_study(args.study)
    storage = _storage(args, study)
    result = tune(study, storage, Path(args.results), args.trials, args.workers)
    for trial in result.get_trials(deepcopy=False):
        value = f"{trial.value:.4g}" if trial.value is not None else "-"
        scores = trial.user_attrs.get("seed_scores", {})
        print(
            f"trial {trial.number:>3} {trial.state.name.lower():<8} value={value:<8} seeds={len(scores)}/{len(study.file.seeds)} {trial.params}"
        )
    complete = result.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if complete:
        print(f"best: trial {result.best_trial.number} value {result.best_value:.4g} {result.best_params}")
    print(f"storage: {storage}")
    return 0


def cmd_tune_report(args: argparse.Namespace) -> int:
    from reachbench.tuning.optimize import open_study
    from reachbench.tuning.report import write_tune_report
    from reachbench.tuning.study_spec import load_study

    study = load_study(args.study)
    out = Path(args.out or f"reports/tune/{study.name}")
    written = write_tune_report(study, open_study(study, _storage(args, study)), out)
    print(f"report: {written[0].resolve()}")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `tune` and `tune-report` subcommands."""
    tune_parser = sub.add_parser(
        "tune",
        help="run or resume an optuna study declared in a study file",
        description="Run (or resume) the optuna study of STUDY.yaml until it holds --trials finished trials. "
        "Each trial runs its params on every seed of the study (ordinary runs, logs reused); the pruner may "
        "stop it at any evaluation mark.",
    )
    tune_parser.add_argument("study", metavar="STUDY.yaml")
    tune_parser.add_argument("--trials", type=int, default=20, help="finished trials the study should hold (default 20)")
    tune_parser.add_argument(
        "--storage", help="optuna storage URL, e.g. postgresql://user@host/db (default: a journal file in results/tune/)"
    )
    tune_parser.add_argument("--workers", type=int, default=1, help="parallel trial worker processes (default 1)")
    add_results_flag(tune_parser)
    tune_parser.set_defaults(handler=cmd_tune)
    tune_report = sub.add_parser(
        "tune-report",
        help="best params, history, importances, slices and a suite snippet of a study",
        description="Write the study's best params with their per-seed scores, its optimization history, "
        "parameter importances and slices, and best_suite.yaml comparing best and base params on fresh seeds.",
    )
    tune_report.add_argument("study", metavar="STUDY.yaml")
    tune_report.add_argument("--storage", help="optuna storage URL (default: the study's journal file in results/tune/)")
    add_results_flag(tune_report)
    tune_report.add_argument("--out", help="output directory (default: reports/tune/<study>)")
    tune_report.set_defaults(handler=cmd_tune_report)
