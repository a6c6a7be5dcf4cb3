"""The reference replication's real-step rates, shipped with the package, for the first
estimate on a machine that has finished no run yet.

`reachbench/data/reference_rates.json` holds the median seconds per real step of the
reference's finished logs by cost key (`reachbench.execution.estimate.cost_keys`: run family, algorithm on
its simulator, algorithm) and the calibration (`reachbench.execution.machine_speed`) timed on the machine
that ran them. On another machine a rate is scaled part by part: the share a run spends in
MuJoCo steps (its real steps and its evaluations' steps, at the reference machine's step
time) by the ratio of the MuJoCo step times, the rest (TD3 updates, model fits, planning: torch)
by the ratio of the TD3 update times.

Regenerate the file from the reference's logs, on the machine that ran them:

    python -m reachbench.execution.reference_rates RESULTS_DIR --manifest reports/paper/data/logs.csv
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from importlib.resources import files
from pathlib import Path

from reachbench.core.config import RunConfig
from reachbench.core.errors import ReachbenchError
from reachbench.execution.machine_speed import CALIBRATION_VERSION, Calibration

DATA_FILE = "data/reference_rates.json"


def evaluation_env_steps(config: RunConfig) -> int:
    """The MuJoCo steps of a run's evaluations: one at the start, one every `every` real
    steps, one at the end unless a mark fell there; each runs every goal for the horizon."""
    steps = config.budget.max_steps(config.env.horizon)
    every = config.evaluation.every
    marks = 2 if every == 0 else 1 + steps // every + (1 if steps % every else 0)
    return marks * config.evaluation.episodes * config.env.horizon


def sim_steps_per_real_step(config: RunConfig) -> float:
    steps = config.budget.max_steps(config.env.horizon)
    return 1.0 + evaluation_env_steps(config) / steps


def scaled_rate(rate: float, config: RunConfig, reference: Calibration, machine: Calibration) -> float:
    """A reference rate (seconds per real step) on `machine`: its simulator share by the
    MuJoCo step ratio, the rest by the TD3 update ratio."""
    sim = min(rate, reference.mujoco_step_seconds * sim_steps_per_real_step(config))
    return (
        sim * machine.mujoco_step_seconds / reference.mujoco_step_seconds
        + (rate - sim) * machine.td3_update_seconds / reference.td3_update_seconds
    )


@dataclass(frozen=True)
class ReferenceRates:
    """Median seconds per real step by cost key on the reference machine, and its calibration."""

    seconds_per_step: dict[str, float]
    logs: dict[str, int]
    calibration: Calibration

    @classmethod
    def from_json(cls, text: str, where: str) -> ReferenceRates | None:
        """The rates of a rates file; None when its calibration was timed another way (an
        older `CALIBRATION_VERSION`), which this machine's timing cannot be compared with."""
        try:
            data = json.loads(text)
            if data["calibration"]["version"] != CALIBRATION_VERSION:
                return None
            rates = {str(k): float(v["seconds_per_step"]) for k, v in data["rates"].items()}
            logs = {str(k): int(v["logs"]) for k, v in data["rates"].items()}
            calibration = Calibration(
                float(data["calibration"]["td3_update_seconds"]), float(data["calibration"]["mujoco_step_seconds"])
            )
        except (ValueError, KeyError, TypeError) as error:
            raise ReachbenchError(f"{where}: not a reference rates file ({type(error).__name__}: {error})") from None
        return cls(rates, logs, calibration)


def rates_file(measured: MeasuredRates, calibration: Calibration) -> str:
    """The text of a rates file."""
    from reachbench.core.provenance import cpu_model

    return (
        json.dumps(
            {
                "about": "median seconds per real step of the reference replication's finished logs by cost key "
                "(reachbench.execution.estimate.cost_keys), and the calibration (reachbench.execution.machine_speed) of the machine that ran "
                "them; regenerate with `python -m reachbench.execution.reference_rates`",
                "finished_logs": measured.used,
                "calibration": {
                    **asdict(calibration),
                    "version": CALIBRATION_VERSION,
                    "cpu": cpu_model(),
                    "timer": "process_time",
                },
                "rates": {
                    key: {
                        "seconds_per_step": round(rate, 6),
                        "logs": measured.logs[key],
                        **({"rows": measured.rows[key]} if key in measured.rows else {}),
                    }
                    for key, rate in sorted(measured.seconds_per_step.items())
                },
            },
            indent=1,
            sort_keys=True,
        )
        + "\n"
    )


def shipped() -> ReferenceRates | None:
    """The rates shipped with the package; None when the file is absent (a trimmed install)."""
    resource = files("reachbench").joinpath(DATA_FILE)
    try:
        text = resource.read_text(encoding="utf-8")
    except (OSError, FileNotFoundError):
        return None
    return ReferenceRates.from_json(text, f"reachbench/{DATA_FILE}")


class CalibratedReference:
    """The reference's rates priced for this machine. The machine is timed (or its cached
    timing read) only when a run needs a reference rate: a results directory whose own logs
    price everything costs nothing."""

    def __init__(self, rates: ReferenceRates, machine: Callable[[], Calibration]) -> None:
        self.rates = rates
        self._machine = machine
        self._calibration: Calibration | None = None

    @property
    def machine(self) -> Calibration:
        if self._calibration is None:
            self._calibration = self._machine()
        return self._calibration

    def run_seconds(self, config: RunConfig, key: str) -> float | None:
        """The run's wall time on this machine from the reference's rate under `key`, if it has one."""
        rate = self.rates.seconds_per_step.get(key)
        if rate is None:
            return None
        return scaled_rate(rate, config, self.rates.calibration, self.machine) * config.budget.max_steps(config.env.horizon)

    def reference_seconds(self, config: RunConfig, key: str) -> float:
        """The run's wall time on the reference machine (for the overall factor an estimate prints)."""
        return self.rates.seconds_per_step[key] * config.budget.max_steps(config.env.horizon)

    def ratios(self) -> tuple[float, float]:
        """This machine's time over the reference machine's: (TD3 update, MuJoCo step)."""
        mine, theirs = self.machine, self.rates.calibration
        return mine.td3_update_seconds / theirs.td3_update_seconds, mine.mujoco_step_seconds / theirs.mujoco_step_seconds


def default_reference() -> CalibratedReference | None:
    """The shipped rates, calibrated on this machine (timed once, then cached)."""
    from reachbench.execution.machine_speed import this_machine

    rates = shipped()
    return CalibratedReference(rates, this_machine) if rates is not None else None


def _manifest_runs(manifest: Path) -> dict[str, tuple[float, str]]:
    """Run id -> (wall seconds, `suites: run label`) of the finished runs of a report's `data/logs.csv`."""
    try:
        with open(manifest, newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as error:
        raise ReachbenchError(f"--manifest {manifest}: cannot read it ({error.strerror})") from None
    needed = {"run_id", "status", "wall_seconds", "suites", "run"}
    if rows and not needed <= set(rows[0]):
        raise ReachbenchError(f"--manifest {manifest}: needs the columns {', '.join(sorted(needed))} (a report's data/logs.csv)")
    return {
        row["run_id"]: (float(row["wall_seconds"]), f"{row['suites']}: {row['run']}")
        for row in rows
        if row["status"] == "done" and row["wall_seconds"]
    }


@dataclass(frozen=True)
class MeasuredRates:
    seconds_per_step: dict[str, float]
    logs: dict[str, int]  # the logs behind each key
    rows: dict[str, list[str]]  # each family's suite rows, where a manifest names them
    used: int  # the logs read


def rates_from_results(root: Path, manifest: Path | None = None) -> MeasuredRates:
    """Median seconds per real step by cost key over the finished logs in `root` (only the
    manifest's finished runs, at its wall seconds, when one is given)."""
    from reachbench.execution.estimate import log_cost
    from reachbench.runlog.files import FINISHED_SUFFIX

    wanted = _manifest_runs(manifest) if manifest is not None else None
    by_key: dict[str, list[float]] = {}
    rows: dict[str, set[str]] = {}
    used = 0
    for path in sorted(Path(root).glob(f"*{FINISHED_SUFFIX}")):
        run_id = path.name.removesuffix(FINISHED_SUFFIX)
        if wanted is not None and run_id not in wanted:
            continue
        cost = log_cost(path)
        if cost is None:
            continue
        keys, rate, steps = cost
        if wanted is not None:
            rate = wanted[run_id][0] / steps
            rows.setdefault(keys[0], set()).add(wanted[run_id][1])
        used += 1
        for key in keys:
            by_key.setdefault(key, []).append(rate)
    return MeasuredRates(
        {k: statistics.median(v) for k, v in by_key.items()},
        {k: len(v) for k, v in by_key.items()},
        {k: sorted(v) for k, v in rows.items()},
        used,
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m reachbench.execution.reference_rates",
        description="Write the reference's rates (reachbench/data/reference_rates.json) from its finished logs, with this "
        "machine's calibration: run it on the machine that ran them.",
    )
    parser.add_argument("results", help="results directory holding the reference's run logs")
    parser.add_argument("--manifest", help="a report's data/logs.csv: only its finished runs, at its wall seconds")
    parser.add_argument(
        "--out", default=str(Path(__file__).parent / DATA_FILE), help="where to write (default: the packaged file)"
    )
    parser.add_argument(
        "--keep-calibration", action="store_true", help="keep the calibration of the file at --out instead of timing this machine"
    )
    args = parser.parse_args(argv)
    out = Path(args.out)
    try:
        measured = rates_from_results(Path(args.results), Path(args.manifest) if args.manifest else None)
        if not measured.seconds_per_step:
            raise ReachbenchError(f"{args.results}: no finished log with a summary to take a rate from")
        if args.keep_calibration:
            kept = ReferenceRates.from_json(out.read_text(encoding="utf-8"), str(out))
            if kept is None:
                raise ReachbenchError(f"{out}: its calibration was timed another way; time this machine instead")
            calibration = kept.calibration
        else:
            from reachbench.execution.machine_speed import measure

            calibration = measure()
    except (ReachbenchError, OSError) as error:
        print(f"reference_rates: error: {error}", file=sys.stderr)
        return 2
    out.write_text(rates_file(measured, calibration), encoding="utf-8")
    print(
        f"wrote {out}: {len(measured.seconds_per_step)} cost keys from {measured.used} finished logs; calibration {calibration}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
