"""How fast this machine does the two things that dominate a run's cost: a TD3 update
(torch, one thread, as every run) and a MuJoCo FetchReach step.

A few seconds of timing, kept per machine in the user's cache directory, so that the
reference's rates (`reachbench.execution.reference_rates`) can price runs on a machine that has finished
none. Times are CPU seconds of this process (`time.process_time`), not wall seconds: a machine
busy with other work gives this process less of a core, not slower cores, and the estimate
assumes a run per core as the reference's runs had.
"""

from __future__ import annotations

import json
import os
import platform
import socket
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

#: Bumped when what is timed changes, so that cached numbers of the old timing are not reused.
CALIBRATION_VERSION = 1
TD3_UPDATES = 40
MUJOCO_STEPS = 300
REPEATS = 3


@dataclass(frozen=True)
class Calibration:
    """CPU seconds per TD3 update (256-sample batch, 256x256 networks) and per MuJoCo step."""

    td3_update_seconds: float
    mujoco_step_seconds: float

    def __post_init__(self) -> None:
        if not (self.td3_update_seconds > 0 and self.mujoco_step_seconds > 0):
            raise ValueError(f"calibration times must be positive (got {self})")


def _fastest(block: Callable[[], None], count: int) -> float:
    """CPU seconds of one call of `block`'s work, from the fastest of `REPEATS` blocks (the
    least disturbed), each of `count` calls."""
    best = float("inf")
    for _ in range(REPEATS):
        start = time.process_time()
        block()
        best = min(best, time.process_time() - start)
    return best / count


def _td3_update_seconds() -> float:
    import numpy as np
    import torch

    from reachbench.components.td3_learner import TD3Learner, TD3LearnerConfig

    rng = np.random.default_rng(0)
    batch = {
        "obs": rng.standard_normal((256, 10), dtype=np.float32),
        "goal": rng.standard_normal((256, 3), dtype=np.float32),
        "action": rng.uniform(-1, 1, (256, 4)).astype(np.float32),
        "reward": -np.ones(256, dtype=np.float32),
        "next_obs": rng.standard_normal((256, 10), dtype=np.float32),
    }
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as every run (reachbench.execution.single_run)
    try:
        learner = TD3Learner(10, 3, 4, TD3LearnerConfig())
        for _ in range(5):
            learner.update(batch)

        def updates() -> None:
            for _ in range(TD3_UPDATES):
                learner.update(batch)

        return _fastest(updates, TD3_UPDATES)
    finally:
        torch.set_num_threads(threads)


def _mujoco_step_seconds() -> float:
    from reachbench.envs import EnvSpec, make_env

    env = make_env(EnvSpec())
    env.reset(seed=0)
    env.action_space.seed(0)

    def steps() -> None:
        for _ in range(MUJOCO_STEPS):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()

    try:
        return _fastest(steps, MUJOCO_STEPS)
    finally:
        env.close()


def measure() -> Calibration:
    """Time this machine now (a few seconds)."""
    return Calibration(td3_update_seconds=_td3_update_seconds(), mujoco_step_seconds=_mujoco_step_seconds())


def machine_key() -> str:
    """What the numbers hold for: this host and CPU, with the torch and MuJoCo versions."""
    from importlib.metadata import PackageNotFoundError, version

    from reachbench.core.provenance import cpu_model

    versions = []
    for package in ("torch", "mujoco"):
        try:
            versions.append(f"{package} {version(package)}")
        except PackageNotFoundError:
            versions.append(f"{package} not installed")
    return " | ".join([socket.gethostname(), cpu_model(), platform.python_version(), *versions, f"v{CALIBRATION_VERSION}"])


def cache_path() -> Path:
    """`$XDG_CACHE_HOME/reachbench/machine-speed.json` (default `~/.cache/...`): the results
    directory may be read-only, or shared by machines of different speeds."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "reachbench" / "machine-speed.json"


def _read_cache(path: Path) -> dict[str, dict[str, float]]:
    try:
        cached = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return cached if isinstance(cached, dict) else {}


def cached(path: Path | None = None) -> Calibration | None:
    """This machine's cached calibration, None when there is none (or it cannot be read)."""
    entry = _read_cache(path or cache_path()).get(machine_key())
    try:
        return Calibration(float(entry["td3_update_seconds"]), float(entry["mujoco_step_seconds"]))  # type: ignore[index]
    except (TypeError, KeyError, ValueError):
        return None


def remember(calibration: Calibration, path: Path | None = None) -> None:
    """Keep `calibration` as this machine's; a cache that cannot be written is no error."""
    path = path or cache_path()
    entries = _read_cache(path)
    entries[machine_key()] = {**asdict(calibration), "measured_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(json.dumps(entries, indent=1, sort_keys=True))
        os.replace(partial, path)
    except OSError:
        pass


def this_machine() -> Calibration:
    """This machine's calibration: cached, or measured now and cached."""
    found = cached()
    if found is None:
        found = measure()
        remember(found)
    return found
