"""Executing one run: env + algorithm + protocol -> one finished MCAP log."""

from __future__ import annotations

import random
import resource
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from tqdm import tqdm

from harness.config import RunConfig
from harness.devices import DeviceConfig, resolve
from harness.envs import make_env, upstream_env_id
from harness.errors import BudgetExhausted
from harness.protocol import Evaluator, EvalResult, RealStepRecorder
from harness.provenance import provenance
from harness.registry import algorithm_source, load_algorithm
from harness.runlog.writer import RunLogWriter, TrainingLog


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


def execute_run(
    config: RunConfig,
    results_dir: Path,
    progress: bool = False,
    on_evaluation: EvaluationHook | None = None,
    on_steps: Callable[[int], None] | None = None,
) -> Path:
    """Run `config` to the end of its budget and return the path of its finished log.

    `on_evaluation` is called with the evaluations so far after each one is logged; it may
    raise to stop the run (a tuning pruner does). `on_steps` is called with the real steps
    so far after every real step (a suite's progress bar; it must be cheap). On any
    exception the partial log is removed and the exception propagates; a finished log is
    only ever created by the final rename.
    """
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
    writer = RunLogWriter(results_dir, config, meta)
    evaluator: Evaluator | None = None
    recorder: RealStepRecorder | None = None
    max_steps = config.budget.max_steps(config.env.horizon)
    bar = tqdm(total=max_steps, desc=config.label(), unit="step", disable=not progress, leave=False)
    try:
        recorder = RealStepRecorder(
            make_env(config.env), max_steps, writer.episode,
            actor=algo_cls.default_actor, budget_episodes=config.budget.episodes,
        )
        recorder.reset(seed=config.seed)
        algorithm = algo_cls(algo_config, recorder, config.seed, TrainingLog(writer, recorder))
        evaluator = Evaluator(config.env, config.evaluation.episodes, config.seed)
        evaluations: list[EvalResult] = []

        def evaluate(step: int) -> None:
            result = evaluator.evaluate(algorithm.predict, step, recorder.episodes)
            evaluations.append(result)
            writer.evaluation(result)
            bar.set_postfix(success=f"{result.success_rate:.2f}")
            if on_evaluation is not None:
                on_evaluation(list(evaluations))

        recorder.on_step(lambda _: bar.update(1))
        if on_steps is not None:
            recorder.on_step(on_steps)
        recorder.every(config.evaluation.every, evaluate)
        # When the second half of the budget starts: its rate is the run's steady cost, past
        # warm-up and learning_starts (what a short probe of the run measures).
        halfway: list[float] = []
        recorder.on_step(lambda step: halfway.append(time.perf_counter()) if step == max_steps // 2 else None)
        started = time.perf_counter()
        evaluate(0)
        try:
            algorithm.train(max_steps)
        except BudgetExhausted:
            pass
        recorder.finish_episode(complete=False)
        if evaluations[-1].step != recorder.real_steps:
            evaluate(recorder.real_steps)
        ended = time.perf_counter()
        wall = ended - started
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
            summary["second_half_seconds"] = round(ended - halfway[0], 3)
            summary["second_half_steps"] = recorder.real_steps - max_steps // 2
        return writer.finish(summary)
    except BaseException:
        writer.abort()
        raise
    finally:
        bar.close()
        for env in (evaluator, recorder):
            if env is not None:
                env.close()
