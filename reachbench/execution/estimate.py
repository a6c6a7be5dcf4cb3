"""What the missing runs of a suite will cost before anyone pays for them.

The cost model is calibrated on this machine: the wall time and real steps recorded in the
summary of every finished log in the results directory, as seconds per real step. A missing
run takes the median rate of the most specific group with finished logs: its run family (the
same algorithm, params, env and evaluation: other seeds or budgets of the same run), else its
algorithm on its simulator, else its algorithm. It costs its budget's upper bound on real
steps times that rate; runs are packed onto the workers longest first.

Where this machine has no finished log of a run's family, the reference's rate for it
(`reachbench.execution.reference_rates`, shipped with the package) prices it, scaled by a few seconds'
calibration of this machine against the reference machine; this machine's logs of the family
supersede it as they come in, and this machine's logs of the algorithm come after it.

A family with no finished log can be priced by a probe (`run --dry-run --probe`): a short
run of its first missing config whose second half (past warm-up and learning_starts) gives
the rate, kept in `<results>/.probes/` and never mistaken for a run.
"""

from __future__ import annotations

import hashlib
import heapq
import json
import statistics
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from mcap.reader import make_reader

from reachbench.core.config import Budget, RunConfig
from reachbench.runlog.files import FINISHED_SUFFIX
from reachbench.runlog.schema import RUN_METADATA, SUMMARY_METADATA


def cost_keys(config: dict) -> tuple[str, str, str]:
    """The cost keys of a run (its config as a JSON dict), most specific first: its family
    (everything but seed and budget), its algorithm on its simulator, its algorithm."""
    family = {k: v for k, v in config.items() if k not in ("seed", "budget")}
    digest = hashlib.sha256(json.dumps(family, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]
    algorithm = str(config["algorithm"])
    return f"family:{digest}", f"{algorithm}@{config['env']['sim']}", algorithm


PROBE_DIR = ".probes"
#: Real steps of a probe (or the run's whole budget when it is shorter).
PROBE_STEPS = 2000


def family_key(config: RunConfig) -> str:
    return cost_keys(config.model_dump(mode="json"))[0]


def log_cost(path: Path) -> tuple[tuple[str, str, str], float, float] | None:
    """(cost keys, seconds per real step, real steps) from a finished log's metadata, if it says."""
    try:
        with open(path, "rb") as stream:
            records = {r.name: r.metadata for r in make_reader(stream).iter_metadata()}
        config = json.loads(records[RUN_METADATA]["config"])
        summary = {k: json.loads(v) for k, v in records[SUMMARY_METADATA].items()}
        steps, seconds = float(summary["real_steps"]), float(summary["wall_seconds"])
        keys = cost_keys(config)
    except Exception:  # damaged, foreign or pre-summary logs simply do not calibrate
        return None
    if steps <= 0 or seconds <= 0:
        return None
    return keys, seconds / steps, steps


class ReferencePrices(Protocol):
    """Another machine's rates priced for this one (`reachbench.execution.reference_rates.CalibratedReference`)."""

    def run_seconds(self, config: RunConfig, key: str) -> float | None:
        """The run's wall time here from the rate under cost key `key`, None if there is none."""

    def reference_seconds(self, config: RunConfig, key: str) -> float:
        """The same run's wall time on the other machine."""

    def ratios(self) -> tuple[float, float]:
        """This machine's time over the other machine's: (TD3 update, MuJoCo step)."""


@dataclass(frozen=True)
class Price:
    """A run's estimated wall time, and whether it comes from the reference's rates."""

    seconds: float
    calibrated: bool = False
    reference_seconds: float = 0.0  # calibrated: the same run on the reference machine


@dataclass(frozen=True)
class CostModel:
    """Median seconds per real step by cost key, with how many finished logs gave each; with
    `reference`, the reference's rates priced for this machine where no log of a run's
    family is here (`reachbench.execution.reference_rates`)."""

    seconds_per_step: dict[str, float] = field(default_factory=dict)
    logs: dict[str, int] = field(default_factory=dict)
    calibration_logs: int = 0
    probes: int = 0
    reference: ReferencePrices | None = None

    @classmethod
    def from_results(cls, root: Path, reference: ReferencePrices | None = None) -> CostModel:
        rates: dict[str, list[float]] = {}
        counted = 0
        for path in sorted(Path(root).glob(f"*{FINISHED_SUFFIX}")):
            cost = log_cost(path)
            if cost is None:
                continue
            keys, rate, _ = cost
            counted += 1
            for key in keys:
                rates.setdefault(key, []).append(rate)
        # A probe prices its family only where no finished log of the family exists.
        probes = 0
        for path in sorted((Path(root) / PROBE_DIR).glob("*.json")):
            try:
                probe = json.loads(path.read_text())
                family, rate = str(probe["family"]), float(probe["seconds_per_step"])
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if family not in rates and rate > 0:
                rates[family] = [rate]
                probes += 1
        medians = {k: statistics.median(v) for k, v in rates.items()}
        return cls(medians, {k: len(v) for k, v in rates.items()}, counted, probes, reference)

    def price(self, config: RunConfig) -> Price | None:
        """The run's estimated wall time: from this machine's logs (or probes) of its family,
        else the reference's rate for its family, else this machine's logs of its algorithm on
        its simulator or of its algorithm, else the reference's for those; None when nothing
        prices it. So a family's own logs supersede the reference as they come in."""
        family, *broader = cost_keys(config.model_dump(mode="json"))
        steps = config.budget.max_steps(config.env.horizon)
        for keys, local in (([family], True), ([family], False), (broader, True), (broader, False)):
            for key in keys:
                if local and key in self.seconds_per_step:
                    return Price(self.seconds_per_step[key] * steps)
                if not local and self.reference is not None:
                    seconds = self.reference.run_seconds(config, key)
                    if seconds is not None:
                        return Price(seconds, calibrated=True, reference_seconds=self.reference.reference_seconds(config, key))
        return None

    def run_seconds(self, config: RunConfig) -> float | None:
        """Estimated wall time of one run, or None when nothing prices it (`price`)."""
        price = self.price(config)
        return price.seconds if price is not None else None

    def slowest_rate_seconds(self, config: RunConfig) -> float | None:
        """A cautious wall time for a run `run_seconds` cannot price: its steps at the slowest
        rate of any group known (None when nothing is priced)."""
        if not self.seconds_per_step:
            return None
        return max(self.seconds_per_step.values()) * config.budget.max_steps(config.env.horizon)


def pack_onto_workers(durations: Iterable[float], workers: int) -> float:
    """Wall time of running `durations` on `workers` parallel workers, longest first, each
    run going to the worker that frees up first."""
    if workers <= 0:
        raise ValueError(f"workers must be positive (got {workers})")
    loads = [0.0] * workers
    for duration in sorted(durations, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + duration)
    return max(loads)


@dataclass(frozen=True)
class Calibrated:
    """The runs of an estimate priced by the reference's rates, and how they were scaled."""

    runs: int
    factor: float  # their estimate over their wall time on the reference machine
    td3_update_ratio: float  # this machine's time over the reference machine's
    mujoco_step_ratio: float

    def describe(self) -> str:
        return (
            f"calibrated from the reference's rates x machine speed {self.factor:.2f} (this machine's time over the "
            f"reference machine's: TD3 update {self.td3_update_ratio:.2f}, MuJoCo step {self.mujoco_step_ratio:.2f})"
        )


@dataclass(frozen=True)
class Estimate:
    runs: int
    wall_seconds: float
    workers: int
    without_data: tuple[str, ...]
    calibration_logs: int
    probes: int = 0
    running: int = 0  # runs in flight, counted at the part they have left
    calibrated: Calibrated | None = None  # the runs that this machine's logs do not price and the reference's do

    def describe(self) -> str:
        if self.runs == 0:
            return "nothing to run"
        if len(self.without_data) and self.wall_seconds == 0:
            return (
                f"no estimate yet for {self.runs} missing run(s): no finished run of {', '.join(self.without_data)} "
                "on this machine, nor in the reference's rates (the estimate is calibrated on finished logs)"
            )
        hours, rest = divmod(int(round(self.wall_seconds)), 3600)
        running = f" ({self.running} running, counted at what is left)" if self.running else ""
        text = f"estimated wall time of {self.runs} missing run(s){running} on {self.workers} worker(s): {hours} h {rest // 60:02d} min"
        probes = f" and {self.probes} probe(s)" if self.probes else ""
        sources = []
        if self.calibrated is None or self.calibration_logs or self.probes:
            sources.append(f"from {self.calibration_logs} finished log(s){probes} on this machine")
        if self.calibrated is not None:
            sources.append(
                f"{self.calibrated.runs} run(s) {self.calibrated.describe()}, no finished log of their family here yet"
            )
        if self.without_data:
            sources.append(f"no finished run yet of {', '.join(self.without_data)}, not counted")
        return text + " (" + "; ".join(sources) + ")"


def estimate(configs: Iterable[RunConfig], model: CostModel, workers: int, done: Mapping[str, float] | None = None) -> Estimate:
    """The wall time of the given (missing) runs; algorithms without calibration are named.
    `done` gives, by run id, the part (0-1) of a run in flight that is done: only the rest counts."""
    configs = list(configs)
    done = done or {}
    durations, unknown = [], set()
    prices = [(config, model.price(config)) for config in configs]
    by_reference = [price for _, price in prices if price is not None and price.calibrated]
    for config, price in prices:
        if price is None:
            unknown.add(config.algorithm)
        else:
            durations.append(price.seconds * (1.0 - min(max(done.get(config.run_id, 0.0), 0.0), 1.0)))
    wall = pack_onto_workers(durations, workers) if durations else 0.0
    running = sum(1 for config in configs if config.run_id in done)
    scaled = None
    if by_reference and model.reference is not None:
        factor = sum(p.seconds for p in by_reference) / sum(p.reference_seconds for p in by_reference)
        scaled = Calibrated(len(by_reference), factor, *model.reference.ratios())
    return Estimate(len(configs), wall, workers, tuple(sorted(unknown)), model.calibration_logs, model.probes, running, scaled)


def probe_config(config: RunConfig, steps: int = PROBE_STEPS) -> RunConfig:
    """A short copy of `config` (at most `steps` real steps, same seed and evaluation)."""
    return config.model_copy(update={"budget": Budget(steps=min(steps, config.budget.max_steps(config.env.horizon)))})


def probe_rate(summary: dict) -> float | None:
    """Seconds per real step of a probe's second half (its whole run if it has no halves)."""
    if summary.get("second_half_steps", 0) > 0:
        return float(summary["second_half_seconds"]) / float(summary["second_half_steps"])
    steps, seconds = float(summary.get("real_steps", 0)), float(summary.get("wall_seconds", 0))
    return seconds / steps if steps > 0 and seconds > 0 else None


def families_to_probe(configs: Iterable[RunConfig], model: CostModel) -> list[RunConfig]:
    """One config per run family that neither a finished log nor a probe prices yet."""
    chosen: dict[str, RunConfig] = {}
    for config in configs:
        key = family_key(config)
        if key not in model.seconds_per_step and key not in chosen:
            chosen[key] = config
    return list(chosen.values())


def write_probe(root: Path, config: RunConfig, summary: dict) -> float | None:
    """Keep a finished probe's rate for its family; returns the rate (None if it has none)."""
    rate = probe_rate(summary)
    if rate is None:
        return None
    folder = Path(root) / PROBE_DIR
    folder.mkdir(parents=True, exist_ok=True)
    key = family_key(config)
    record = {"family": key, "algorithm": config.algorithm, "seconds_per_step": rate, "summary": summary}
    (folder / f"{key.removeprefix('family:')}.json").write_text(json.dumps(record, indent=1, sort_keys=True))
    return rate
