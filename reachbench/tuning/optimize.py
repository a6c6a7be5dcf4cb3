"""Running a study: each trial scores its params on every listed seed in turn. At each
evaluation mark of a seed the objective of that seed so far is reported to optuna, so the
pruner can stop a bad trial inside its first seed. Every seed is an ordinary run with an
ordinary log, reused when it already exists."""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing
import os
import socket
import threading
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import pandas as pd
from optuna.storages import JournalStorage, RetryHeartbeatStaleTrialCallback
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState
from tqdm import tqdm

from reachbench.core.config import RunConfig
from reachbench.core.errors import ReachbenchError
from reachbench.core.protocol import EvalResult
from reachbench.execution.single_run import execute_run
from reachbench.reports.metrics import RunData, compute_metric, higher_is_better
from reachbench.runlog.files import process_alive
from reachbench.runlog.reader import RunLog, read_run
from reachbench.store.results_dir import ResultStore
from reachbench.tuning.study_spec import ParamSpace, Study, decode_choice, encode_choice, load_study

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)

# Database storages: a worker records a heartbeat this often while its trial runs; a
# RUNNING trial silent for the grace period (its worker died, on any host) is failed by the
# next worker and retried with the same params, at most RETRIES times. (Optuna 4.9 renamed
# RetryFailedTrialCallback, now a deprecated alias, to RetryHeartbeatStaleTrialCallback.)
HEARTBEAT_SECONDS = 60
GRACE_SECONDS = 180
RETRIES = 2


def default_storage(study: Study, results: Path) -> str:
    return f"journal:{results / 'tune' / (study.name + '.journal')}"


def open_storage(url: str) -> optuna.storages.BaseStorage:
    """`journal:PATH` is an embedded, multi-process-safe file; anything else is a database URL."""
    if url.startswith("journal:"):
        path = Path(url.removeprefix("journal:"))
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    # Workers started together race to create optuna's tables; the loser retries. PostgreSQL
    # reports the lost race as a duplicate key (IntegrityError) or as "relation already
    # exists" (ProgrammingError), depending on how far the winner got.
    for attempt in range(6):
        try:
            with warnings.catch_warnings():  # optuna marks the heartbeat experimental
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(
                    url,
                    engine_kwargs={"pool_pre_ping": True},
                    heartbeat_interval=HEARTBEAT_SECONDS,
                    grace_period=GRACE_SECONDS,
                    heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=RETRIES),
                )
        except Exception as error:  # sqlalchemy/driver errors: say which URL and why
            if attempt == 5 or not _lost_schema_race(error):
                raise ReachbenchError(f"--storage {url}: cannot open ({type(error).__name__}: {error})") from None
            time.sleep(0.5 * (attempt + 1))
    raise AssertionError("unreachable")


def _lost_schema_race(error: BaseException) -> bool:
    """Whether `error`, or an error it wraps, says another process created the table or row first."""
    cause: BaseException | None = error
    seen: set[int] = set()
    while cause is not None and id(cause) not in seen:  # a chain can loop back on itself
        seen.add(id(cause))
        text = f"{type(cause).__name__}: {cause}"[:2000].lower()
        if ("integrityerror" in text or "programmingerror" in text) and ("already exists" in text or "duplicate" in text):
            return True
        cause = cause.__cause__ or cause.__context__
    return False


def _sampler(study: Study, shared: bool, trials_before: int) -> optuna.samplers.BaseSampler:
    """Seeded as the study says. A resumed study mixes in how many trials it has, and when
    several workers share it each mixes in its process id: a sampler seeded as before would
    propose the same params again (a random sampler would never explore anything new, and
    TPE's first `n_startup_trials` are random). Shared TPE also uses the constant liar:
    trials still running count as bad results, so concurrent workers spread out instead of
    all proposing next to the same best trial."""
    spec = study.file.sampler
    seed = spec.seed if trials_before == 0 else (spec.seed * 1_000_003 + trials_before) % 2**32
    if shared:
        seed = (seed * 1_000_003 + os.getpid()) % 2**32
    if spec.type == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=spec.n_startup_trials, constant_liar=shared)


def _pruner(study: Study) -> optuna.pruners.BasePruner:
    spec = study.file.pruner
    if spec.type == "none":
        return optuna.pruners.NopPruner()
    # The warm-up skips the first seed's first marks: at step 0 every trial is an untrained policy.
    return optuna.pruners.MedianPruner(n_startup_trials=spec.n_startup_trials, n_warmup_steps=spec.warmup_marks)


def open_study(study: Study, storage_url: str, shared: bool = False) -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    direction = "maximize" if higher_is_better(study.file.objective) else "minimize"
    optuna_study = optuna.create_study(
        study_name=study.name,
        storage=open_storage(storage_url),
        pruner=_pruner(study),
        direction=direction,
        load_if_exists=True,
    )
    optuna_study.sampler = _sampler(study, shared, len(optuna_study.get_trials(deepcopy=False)))
    return optuna_study


def _suggest(trial: optuna.Trial, name: str, space: ParamSpace) -> Any:
    if space.type == "categorical":
        assert space.choices is not None
        return decode_choice(space, trial.suggest_categorical(name, [encode_choice(c) for c in space.choices]))
    assert space.low is not None and space.high is not None
    if space.type == "int":
        return trial.suggest_int(name, int(space.low), int(space.high), log=space.log, step=int(space.step or 1))
    return trial.suggest_float(name, space.low, space.high, log=space.log, step=space.step)


def marks_per_run(config: RunConfig) -> int:
    """The most evaluations one run makes: at step 0, after each full period, and at the end."""
    max_steps = config.budget.max_steps(config.env.horizon)
    every = config.evaluation.every
    if every <= 0:
        return 2
    return 1 + max_steps // every + (1 if max_steps % every else 0)


class SeedReporter:
    """Reports one seed's objective so far at each of its evaluation marks and asks the
    pruner; raises `optuna.TrialPruned` to stop the trial there. The optuna step of mark k
    of the i-th seed is i * marks_per_run + k, so steps keep increasing across seeds and a
    pruner compares trials at the same seed and mark."""

    def __init__(self, trial: optuna.Trial, study: Study, config: RunConfig, seed_index: int) -> None:
        self.trial, self.study, self.config = trial, study, config
        self.marks = marks_per_run(config)
        self.first_step = seed_index * self.marks
        self.reported: set[int] = set()

    def _score(self, evaluations: pd.DataFrame, episodes: pd.DataFrame) -> float:
        budget = self.config.budget.max_steps(self.config.env.horizon)
        return compute_metric(RunData(episodes, evaluations, budget), self.study.file.objective)

    def _report(self, value: float, mark: int) -> None:
        if np.isnan(value):  # an episode metric cannot be told from evaluations alone
            return
        self.trial.report(value, self.first_step + mark)
        self.reported.add(mark)
        if self.trial.should_prune():
            raise optuna.TrialPruned(f"pruned at evaluation {mark} of seed {self.config.seed} with {value:.4g}")

    def during_run(self, evaluations: list[EvalResult]) -> None:
        """The evaluation hook of a running seed; its last mark is reported by `finish`."""
        mark = len(evaluations) - 1
        if mark < self.marks - 1:
            frame = pd.DataFrame([dataclasses.asdict(e) for e in evaluations])
            self._report(self._score(frame, pd.DataFrame()), mark)

    def finish(self, log: RunLog) -> float:
        """Report the finished seed's marks (all of them when its log was reused) and return its score."""
        evaluations = log.evaluations.reset_index(drop=True)
        for mark in range(min(len(evaluations), self.marks) - 1):
            if mark not in self.reported:
                self._report(self._score(evaluations.iloc[: mark + 1], pd.DataFrame()), mark)
        score = self._score(evaluations, log.episodes)
        self._report(score, self.marks - 1)
        return score


def score_trial(trial: optuna.Trial, study: Study, store: ResultStore) -> float:
    """Mean of the objective over the study's seeds; see `SeedReporter` for what the
    pruner sees along the way."""
    params = {name: _suggest(trial, name, space) for name, space in study.file.search.items()}
    trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
    scores: dict[str, float] = {}
    runs: dict[str, str] = {}
    for index, seed in enumerate(study.file.seeds):
        config = study.run_config(params, seed)
        reporter = SeedReporter(trial, study, config, index)
        path = store.log(config.run_id)
        if store.status(config.run_id) == "corrupt":
            store.set_aside(config.run_id)
        if not path.exists():
            # A prune inside the run raises from its evaluation hook: the run removes its
            # partial log, so no unfinished seed is ever published or reused.
            path = execute_run(config, store.root, on_evaluation=reporter.during_run)
        scores[str(seed)], runs[str(seed)] = reporter.finish(read_run(path)), config.run_id
        trial.set_user_attr("seed_scores", scores)
        trial.set_user_attr("run_ids", runs)
    return float(np.mean(list(scores.values())))


def _fail_dead_trials(optuna_study: optuna.Study) -> int:
    """Trials left RUNNING by a worker of this host that no longer exists (killed, Ctrl-C)
    are marked failed and their params enqueued again; their finished seeds are reused."""
    host = socket.gethostname()
    revived = 0
    for trial in optuna_study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = str(trial.user_attrs.get("worker", ""))
        name, _, pid = worker.rpartition(":")
        if name != host or not pid.isdigit() or process_alive(int(pid)):
            continue
        optuna_study._storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
        optuna_study.enqueue_trial(trial.params, skip_if_exists=False)
        revived += 1
    return revived


def _enqueue_first(optuna_study: optuna.Study, study: Study) -> None:
    if not optuna_study.trials:
        for params in study.file.enqueue:
            optuna_study.enqueue_trial({k: encode_choice(v) for k, v in params.items()})


def run_worker(study_path: str, storage_url: str, results: str, total_trials: int, shared: bool) -> None:
    """One worker: trials until the study holds `total_trials` finished ones."""
    import torch

    torch.set_num_threads(1)
    study = load_study(study_path)
    optuna_study = open_study(study, storage_url, shared)
    store = ResultStore(Path(results))
    stop = optuna.study.MaxTrialsCallback(total_trials, states=FINISHED)
    if len(optuna_study.get_trials(deepcopy=False, states=FINISHED)) >= total_trials:
        return
    optuna_study.optimize(
        lambda trial: score_trial(trial, study, store),
        callbacks=[stop],
        catch=(Exception,),
        gc_after_trial=True,
    )


def _best(trials: list[optuna.trial.FrozenTrial], maximize: bool) -> float | None:
    values = [t.value for t in trials if t.state == TrialState.COMPLETE and t.value is not None]
    return (max(values) if maximize else min(values)) if values else None


@contextlib.contextmanager
def _progress_bar(optuna_study: optuna.Study, total_trials: int) -> Iterator[None]:
    """One bar over the study's finished trials, whichever worker process (or host) finishes
    them: a thread reads the storage each second."""
    bar = tqdm(total=total_trials, desc=optuna_study.study_name, unit="trial", dynamic_ncols=True)
    maximize = optuna_study.direction == optuna.study.StudyDirection.MAXIMIZE
    stop = threading.Event()
    shown: list[tuple[int, str]] = []  # the state last drawn

    def update() -> None:
        finished = optuna_study.get_trials(deepcopy=False, states=FINISHED)
        best = _best(finished, maximize)
        pruned = sum(t.state == TrialState.PRUNED for t in finished)
        state = (min(len(finished), total_trials), ("" if best is None else f"best={best:.4g} ") + f"pruned={pruned}")
        if shown == [state]:
            return  # redrawn on change only: a log file gets one line per finished trial
        shown[:] = [state]
        bar.n = state[0]
        bar.set_postfix_str(state[1], refresh=False)
        bar.refresh()

    def poll() -> None:
        while not stop.wait(1.0):
            update()

    update()
    thread = threading.Thread(target=poll, name="tune-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        update()
        bar.close()


def tune(study: Study, storage_url: str, results: Path, total_trials: int, workers: int) -> optuna.Study:
    """Run (or resume) `study` until it holds `total_trials` finished trials."""
    optuna_study = open_study(study, storage_url)
    revived = _fail_dead_trials(optuna_study)
    if revived:
        print(f"{study.name}: {revived} interrupted trial(s) marked failed and enqueued again")
    _enqueue_first(optuna_study, study)
    # A database may be shared with `tune` processes on other machines.
    shared = workers > 1 or not storage_url.startswith("journal:")
    args = (str(study.path), storage_url, str(results), total_trials, shared)
    with _progress_bar(optuna_study, total_trials):
        if workers == 1:
            run_worker(*args)
        else:
            context = multiprocessing.get_context("spawn")
            processes = [context.Process(target=run_worker, args=args) for _ in range(workers)]
            for process in processes:
                process.start()
            for process in processes:
                process.join()
    return open_study(study, storage_url)
