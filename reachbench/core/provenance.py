"""What produced a run: package versions, git commit, interpreter, host and CPU."""

from __future__ import annotations

import os
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

TRACKED_PACKAGES = (
    "reachbench",
    "gymnasium-robotics",
    "gymnasium",
    "mujoco",
    "pybullet",
    "torch",
    "stable-baselines3",
    "numpy",
    "mcap",
)

_REPO_ROOT = Path(__file__).resolve().parents[2]


def package_versions() -> dict[str, str]:
    versions = {}
    for name in TRACKED_PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def git_commit() -> str:
    """HEAD's commit, with '+dirty' when tracked files differ from it; 'unknown' outside git."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=_REPO_ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=_REPO_ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def cpu_model() -> str:
    """The CPU's model name with its family and model numbers (a virtual machine's name is
    often generic: 'Intel(R) Xeon(R) Processor'); 'unknown' where the OS does not say."""
    fields: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if not key.strip():
                break  # the first processor's block is enough
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or "unknown"
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name


#: Environment variables that choose the instruction set of torch's math kernels.
KERNEL_DISPATCH_VARIABLES = ("MKL_ENABLE_INSTRUCTIONS", "MKL_CBWR", "ONEDNN_MAX_CPU_ISA", "ATEN_CPU_CAPABILITY")


def cpu() -> dict[str, object]:
    """The CPU, the instruction set torch dispatches to on it, and the variables that steer
    that choice. A seeded run is bit-identical only where these match: on 2026-12-17 a TD3
    run with MKL's, oneDNN's and torch's own kernels held to AVX2 instead of AVX512 diverged
    after 10 episodes on the same machine (docs/replication.md)."""
    import torch  # here, not at import: `import reachbench` stays light

    return {
        "model": cpu_model(),
        "torch_capability": str(torch.backends.cpu.get_cpu_capability()),
        "dispatch_variables": {name: os.environ[name] for name in KERNEL_DISPATCH_VARIABLES if name in os.environ},
    }


def provenance() -> dict[str, object]:
    return {
        "versions": package_versions(),
        "git_commit": git_commit(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "host": platform.node(),
        "cpu": cpu(),
    }
