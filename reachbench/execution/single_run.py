"""Executing one run: env + algorithm + protocol -> one finished MCAP log."""

from __future__ import annotations

import random
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from reachbench.core.algorithm_registry import algorithm_source, load_algorithm
from reachbench.core.config import RunConfig
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.core.errors import BudgetExhausted, ReachbenchError
from reachbench.core.protocol import EvalResult, Evaluator, RealStepRecorder
from reachbench.core.provenance import provenance
from reachbench.envs import make_env, upstream_env_id
from reachbench.execution.checkpoint import (
    DEFAULT_CHECKPOINT_EVERY,
    Checkpointer,
    SnapshotHook,
    global_rng_state,
    set_global_rng_state,
)
from reachbench.runlog.writer import RunLogWriter, TrainingLog
from reachbench.store.snapshot import Snapshot, SnapshotRefused, identity, load_snapshot, remove_snapshot, snapshot_path


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


EvaluationHook = Callable[[list[EvalResult]], None]


def peak_rss_mb() -> float:
    """This process's peak resident memory so far, in MiB (for a suite worker: over every run it has run)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # Linux reports KiB, macOS bytes.
    return round(peak / (1024 * 1024 if sys.platform == "darwin" else 1024), 1)


def find_snapshot(results_dir: Path, config: RunConfig, expected: dict) -> Snapshot | None:
    """The run's snapshot in `results_dir` if there is one to resume from; a refused one is
    left in place (the run's first snapshot replaces it) and its reason printed."""
    path = snapshot_path(results_dir, config.run_id)
    if not path.exists():
        return None
    try:
        return load_snapshot(path, expected)
    except SnapshotRefused as refused:
        print(f"{config.label()}: starting from zero, snapshot refused: {refused}", file=sys.stderr)
        return None


class _UnusableSnapshot(Exception):
    """A snapshot that passed its checks but could not be taken back into the run's objects."""


def execute_run(
    config: RunConfig,
    results_dir: Path,
    progress: bool = False,
    on_evaluation: EvaluationHook | None = None,
    on_steps: Callable[[int], None] | None = None,
    checkpoint_every: float | None = DEFAULT_CHECKPOINT_EVERY,
    on_snapshot: SnapshotHook | None = None,
) -> Path:
    """Run `config` to the end of its budget and return the path of its finished log.

    `on_evaluation` is called with the evaluations so far after each one is logged; it may
    raise to stop the run (a tuning pruner does). `on_steps` is called with the real steps
    so far after every real step (a suite's progress bar; it must be cheap). On any
    exception the partial log is removed and the exception propagates; a finished log is
    only ever created by the final rename.

    A valid snapshot of the run in `results_dir` is resumed from: the log then ends as the
    uninterrupted run's would (wall times aside). While the run trains, a snapshot is
    written at the first evaluation mark `checkpoint_every` seconds after the last one
    (None: never), at the algorithm's next safe point; `on_snapshot` is called after each.
    The snapshot outlives a run that raises (the next attempt resumes from it), unless
    `on_evaluation` stopped the run; it is removed when the run finishes.
    """
    arguments = (config, results_dir, progress, on_evaluation, on_steps, checkpoint_every, on_snapshot)
    try:
        return _execute(*arguments, resume=True)
    except _UnusableSnapshot as unusable:
        print(f"{config.label()}: starting from zero, snapshot refused: {unusable}", file=sys.stderr)
        remove_snapshot(results_dir, config.run_id)
        return _execute(*arguments, resume=False)


def _execute(
    config: RunConfig,
    results_dir: Path,
    progress: bool,
    on_evaluation: EvaluationHook | None,
    on_steps: Callable[[int], None] | None,
    checkpoint_every: float | None,
    on_snapshot: SnapshotHook | None,
    resume: bool,
) -> Path:
    # One torch thread per training process: the cores go to parallel runs.
    torch.set_num_threads(1)
    seed_everything(config.seed)
    algo_cls = load_algorithm(config.algorithm)
    algo_config = algo_cls.Config.model_validate(config.params)
    meta = provenance()
    meta["env_id"] = upstream_env_id(config.env)
    meta["algorithm_source"] = algorithm_source(config.algorithm)
    if isinstance(algo_config, DeviceConfig):
        # Which device computed the numbers: `auto` is one run id on every machine, so the
        # log says where it resolved (and a cuda run on a node without one stops here).
        meta["torch_device"] = str(resolve(algo_config.device))
    expected = identity(config.run_id, config.canonical_json(), meta["algorithm_source"])
    snapshot = find_snapshot(results_dir, config, expected) if resume else None
    saved = snapshot.state if snapshot is not None else None
    writer_state = None
    if saved is not None:
        # The progress file counts finished episodes; the snapshot's step is the recorder's.
        counts = {key: saved["recorder"][key] for key in ("real_steps", "episodes")}
        writer_state = {**saved["writer"], "progress": {**saved["writer"]["progress"], **counts}}
    writer = RunLogWriter(results_dir, config, meta, resume=writer_state)
    evaluator: Evaluator | None = None
    recorder: RealStepRecorder | None = None
    max_steps = config.budget.max_steps(config.env.horizon)
    bar = tqdm(total=max_steps, desc=config.label(), unit="step", disable=not progress, leave=False)
    stopped_by_caller = False
    try:
        recorder = RealStepRecorder(
            make_env(config.env),
            max_steps,
            writer.episode,
            actor=algo_cls.default_actor,
            budget_episodes=config.budget.episodes,
        )
        recorder.reset(seed=config.seed)
        algorithm = algo_cls(algo_config, recorder, config.seed, TrainingLog(writer, recorder))
        evaluator = Evaluator(config.env, config.evaluation.episodes, config.seed)
        evaluations: list[EvalResult] = []
        # The run's own time: this attempt's plus what the attempts before its snapshot took.
        clock_start, earlier = time.perf_counter(), 0.0
        # When the second half of the budget starts: its rate is the run's steady cost, past
        # warm-up and learning_starts (what a short probe of the run measures).
        halfway: list[float] = []

        def elapsed() -> float:
            return earlier + time.perf_counter() - clock_start

        def capture() -> dict:
            algorithm_state = algorithm.state_dict()
            if algorithm_state is None:
                raise ReachbenchError(f"algorithm {config.algorithm!r} takes no snapshot (its state_dict() is None)")
            return {
                "algorithm": algorithm_state,
                "recorder": recorder.state_dict(),
                "evaluator": evaluator.state_dict(),
                "writer": writer.state_dict(),
                "evaluations": evaluations,
                "elapsed": elapsed(),
                "halfway": list(halfway),
                "rng": global_rng_state(),
            }

        checkpointer = Checkpointer(
            snapshot_path(results_dir, config.run_id),
            expected,
            checkpoint_every,
            capture,
            lambda: {
                "real_steps": recorder.real_steps,
                "episodes": recorder.episodes,
                "budget_steps": config.budget.steps,
                "budget_episodes": config.budget.episodes,
            },
            on_snapshot,
            marks=config.evaluation.every > 0,
        )
        algorithm._safe_point_hook = checkpointer.safe_point

        def evaluate(step: int) -> None:
            nonlocal stopped_by_caller
            result = evaluator.evaluate(algorithm.predict, step, recorder.episodes)
            evaluations.append(result)
            writer.evaluation(result)
            bar.set_postfix(success=f"{result.success_rate:.2f}")
            if on_evaluation is not None:
                try:
                    on_evaluation(list(evaluations))
                except BaseException:
                    stopped_by_caller = True
                    raise

        def mark(step: int) -> None:
            evaluate(step)
            checkpointer.evaluation_mark()

        if saved is not None:
            try:
                algorithm.load_state_dict(saved["algorithm"])
                recorder.load_state_dict(saved["recorder"])
                evaluator.load_state_dict(saved["evaluator"])
            except Exception as error:  # noqa: BLE001 - whatever does not fit, the run starts afresh
                path = snapshot_path(results_dir, config.run_id).name
                raise _UnusableSnapshot(f"{path}: does not fit this run's objects ({type(error).__name__}: {error})") from None
            evaluations.extend(saved["evaluations"])
            earlier, halfway[:] = saved["elapsed"], saved["halfway"]
            # Last: building the algorithm (SB3 seeds them) drew from the global generators.
            set_global_rng_state(saved["rng"])
            print(f"{config.label()}: resuming from its snapshot at real step {recorder.real_steps}", file=sys.stderr)
        bar.update(recorder.real_steps)
        recorder.on_step(lambda _: bar.update(1))
        if on_steps is not None:
            recorder.on_step(on_steps)
            if saved is not None:
                on_steps(recorder.real_steps)  # the suite's bar starts a resumed run at its snapshot
        recorder.every(config.evaluation.every, mark)
        recorder.on_step(lambda step: halfway.append(elapsed()) if step == max_steps // 2 else None)
        clock_start = time.perf_counter()
        if saved is None:
            evaluate(0)
        try:
            algorithm.train(max_steps)
        except BudgetExhausted:
            pass
        recorder.finish_episode(complete=False)
        if evaluations[-1].step != recorder.real_steps:
            evaluate(recorder.real_steps)
        wall = elapsed()
        summary = {
            "real_steps": recorder.real_steps,
            "virtual_steps": recorder.virtual_steps,
            "episodes": recorder.episodes,
            "final_success_rate": evaluations[-1].success_rate,
            "wall_seconds": round(wall, 3),
            "real_steps_per_second": round(recorder.real_steps / wall, 3) if wall > 0 else 0.0,
            "peak_rss_mb": peak_rss_mb(),
        }
        if halfway:
            summary["second_half_seconds"] = round(wall - halfway[0], 3)
            summary["second_half_steps"] = recorder.real_steps - max_steps // 2
        final = writer.finish(summary)
        remove_snapshot(results_dir, config.run_id)
        return final
    except BaseException:
        writer.abort()
        if stopped_by_caller:
            remove_snapshot(results_dir, config.run_id)
        raise
    finally:
        bar.close()
        for env in (evaluator, recorder):
            if env is not None:
                env.close()
