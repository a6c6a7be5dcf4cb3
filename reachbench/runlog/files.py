"""A run log's files in the results directory: their names, the partial file of a run in
flight and the process that owns it, durable writes, publication under the finished name,
and the progress file beside the partial.

A run writes `<run_id>.<pid>@<host>.mcap.partial` and links it to `<run_id>.mcap` only when
it finished, so a killed run never leaves a file that looks complete.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from reachbench.core.config import RunConfig

FINISHED_SUFFIX = ".mcap"
PARTIAL_SUFFIX = ".mcap.partial"
PROGRESS_SUFFIX = ".progress.json"
CORRUPT_SUFFIX = ".mcap.corrupt"
MCAP_MAGIC = b"\x89MCAP0\r\n"


def log_path(results_dir: Path, run_id: str) -> Path:
    return Path(results_dir) / f"{run_id}{FINISHED_SUFFIX}"


def process_alive(pid: int) -> bool:
    """Whether `pid` is a live process on this host. A killed process stays a zombie until
    its new parent reaps it (seconds, or never under some container inits): that is dead."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return _process_state(pid) not in ("Z", "X", None)


def _process_state(pid: int) -> str | None:
    """The state letter of /proc/<pid>/stat; "R" where /proc is not available."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return None if Path("/proc/self/stat").exists() else "R"
    except OSError:
        return "R"
    return stat.rpartition(")")[2].split()[0]


def partial_owner(partial: Path, run_id: str) -> tuple[int | None, str]:
    """The pid (None if the name holds none) and host in the name of a partial or progress file."""
    suffix = PARTIAL_SUFFIX if partial.name.endswith(PARTIAL_SUFFIX) else PROGRESS_SUFFIX
    pid, _, host = partial.name[len(run_id) + 1 : -len(suffix)].partition("@")
    return (int(pid) if pid.isdigit() else None), host


def process_started(pid: int) -> int | None:
    """When a process of this host started, in clock ticks since boot (the 22nd field of
    /proc/<pid>/stat): with its pid it names one process; None where /proc does not say."""
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def owner_alive(pid: int | None, host: str, started: int | None = None) -> bool | None:
    """Whether the process that owns a partial file is alive; None for another host's
    process, which this host cannot see. With `started` (the owner's start, from its progress
    file), a live process with that pid that started otherwise is a newcomer (a pid reused
    after a reboot or a container's restart), not the owner."""
    if host not in ("", socket.gethostname()):
        return None
    if pid is None or not process_alive(pid):
        return False
    return started is None or process_started(pid) in (None, started)


def remove_stale_partials(directory: Path, run_id: str) -> None:
    """Partial and progress files of this run left by processes of this host that died
    (SIGKILL, OOM). Another host's are left alone: on a shared filesystem its process may be
    alive."""
    for suffix in (PARTIAL_SUFFIX, PROGRESS_SUFFIX):
        for path in directory.glob(f"{run_id}.*{suffix}"):
            pid, host = partial_owner(path, run_id)
            progress = read_progress(directory / f"{run_id}.{pid}@{host}{PROGRESS_SUFFIX}")
            if pid is not None and owner_alive(pid, host, (progress or {}).get("owner_started")) is False:
                path.unlink(missing_ok=True)


def read_progress(path: Path) -> dict[str, Any] | None:
    """A progress file's content, or None where there is none that can be read."""
    try:
        progress = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return progress if isinstance(progress, dict) else None


def is_complete_log(path: Path) -> bool:
    """Whether `path` is a whole MCAP file (magic at both ends); a truncated or damaged file
    left by a crash of the machine or by a copy is not."""
    try:
        with open(path, "rb") as stream:
            head = stream.read(len(MCAP_MAGIC))
            stream.seek(0, os.SEEK_END)
            if stream.tell() < 2 * len(MCAP_MAGIC):
                return False
            stream.seek(-len(MCAP_MAGIC), os.SEEK_END)
            tail = stream.read(len(MCAP_MAGIC))
    except OSError:
        return False
    return head == MCAP_MAGIC and tail == MCAP_MAGIC


def write_durably(path: Path, data: bytes) -> None:
    with open(path, "wb") as stream:
        stream.write(data)
        stream.flush()
        os.fsync(stream.fileno())


def publish(partial: Path, final: Path) -> Path:
    """Give a complete log its finished name, unless another process finished the same run
    first: a finished log is never replaced (the run is deterministic, so both are equal)."""
    try:
        os.link(partial, final)  # atomic, and fails if `final` exists
    except FileExistsError:
        pass
    partial.unlink()
    return final


def partial_path_for(final: Path) -> Path:
    """One partial file per process and host: two processes computing the same run (on one
    machine or on several sharing a filesystem) never share one."""
    owner = f"{os.getpid()}@{socket.gethostname()}"
    return final.with_name(f"{final.name.removesuffix(FINISHED_SUFFIX)}.{owner}{PARTIAL_SUFFIX}")


def progress_path_for(partial: Path) -> Path:
    return partial.with_name(partial.name.removesuffix(PARTIAL_SUFFIX) + PROGRESS_SUFFIX)


class ProgressFile:
    """How far a run is, rewritten whole (write, then rename) at most once a second and at
    every evaluation, so that a reader never sees half a file."""

    MIN_INTERVAL_S = 1.0

    def __init__(self, path: Path, config: RunConfig, resume: dict[str, Any] | None = None) -> None:
        self.path = path
        self._state: dict[str, Any] = (
            {**resume, "resumed_from_step": resume["real_steps"]}
            if resume is not None
            else {
                "run_id": config.run_id,
                "label": config.label(),
                "budget_steps": config.budget.steps,
                "budget_episodes": config.budget.episodes,
                "started_at": time.time(),
                "episodes": 0,
                "real_steps": 0,
                "last_evaluation": None,
            }
        )
        # Beside the pid, so that a reader can tell this process from a later one with its pid.
        self._state["owner_started"] = process_started(os.getpid())
        self._written_at = 0.0
        self._write()

    def episode(self, index: int, real_steps: int) -> None:
        self._state.update(episodes=index + 1, real_steps=real_steps)
        if time.monotonic() - self._written_at >= self.MIN_INTERVAL_S:
            self._write()

    def evaluation(self, step: int, success_rate: float) -> None:
        self._state["last_evaluation"] = {"step": step, "success_rate": success_rate}
        self._write()

    def _write(self) -> None:
        self._state["updated_at"] = time.time()
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        try:
            tmp.write_text(json.dumps(self._state))
            os.replace(tmp, self.path)
        except OSError:
            pass  # progress is for the eye; a full disk or a vanished directory must not end the run
        self._written_at = time.monotonic()

    def state_dict(self) -> dict[str, Any]:
        return dict(self._state)

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)
