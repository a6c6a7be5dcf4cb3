"""Pricing run families no finished log prices yet: a short probe run of each."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from reachbench.execution.estimate import CostModel, families_to_probe, probe_config, write_probe
from reachbench.execution.executors import LocalProcessExecutor, RunOutcome, RunTask
from reachbench.execution.suite_estimate import missing_configs
from reachbench.runlog.reader import read_run


def probe_families(plans: list, store: Any, workers: int, retry_failed: bool) -> None:
    """Run a short probe of every run family that no finished log prices yet, in parallel, and
    keep each one's rate under `<results>/.probes/` (the probes' own logs are thrown away)."""

    missing = missing_configs(plans, retry_failed)
    configs = families_to_probe(missing, CostModel.from_results(store.root))
    missing_ids = {config.run_id for config in missing}
    if not configs:
        print("  every run family is priced already (finished logs or probes)")
        return
    probes = {config.run_id: config for config in map(probe_config, configs)}
    print(
        f"  probing {len(probes)} run famil{'y' if len(probes) == 1 else 'ies'} without a finished log "
        f"(each at most {max(c.budget.max_steps(c.env.horizon) for c in probes.values())} real steps) on {workers} worker(s)",
        flush=True,
    )
    tasks = [RunTask(run_id, config.label(), config.model_dump_json()) for run_id, config in probes.items()]

    def on_outcome(outcome: RunOutcome) -> None:
        config = probes[outcome.run_id]
        if not outcome.ok or outcome.log is None:
            last = (outcome.error or "").strip().splitlines()[-1:] or ["unknown error"]
            print(f"  probe FAILED {config.label()}: {last[0]}", flush=True)
            return
        if config.run_id in missing_ids:
            # A run no longer than a probe is its own probe: keep it as the run's finished log
            # (copied under a temporary name, then renamed: a finished log only ever appears whole).
            store.root.mkdir(parents=True, exist_ok=True)
            partial = store.root / f"{config.run_id}.probe-partial"
            shutil.copyfile(outcome.log, partial)
            os.replace(partial, store.log(config.run_id))
            print(f"  probe {config.label()}: the whole run, kept as its log", flush=True)
            return
        rate = write_probe(store.root, config, read_run(Path(outcome.log)).summary)
        print(
            f"  probe {config.label()}: {1 / rate:.1f} real steps/s" if rate else f"  probe {config.label()}: no rate", flush=True
        )

    with tempfile.TemporaryDirectory(prefix="reachbench-probes-") as scratch:
        LocalProcessExecutor(workers).run(tasks, Path(scratch), on_outcome)
