"""Wall time of the same suite (4 equal runs) on a local Ray cluster with 2 CPUs vs the
local process pool with 2 jobs."""

from __future__ import annotations

import io
import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from reachbench.benchmarks.common import Row
from reachbench.benchmarks.suite_parallelism import SUITE
from reachbench.core.suite import load_suite
from reachbench.execution.executors import Executor, LocalProcessExecutor
from reachbench.execution.suite_runner import run_suite
from reachbench.store.results_dir import ResultStore


def _wall_seconds(executor: Executor) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "suite.yaml"
        path.write_text(yaml.safe_dump(SUITE))
        started = time.perf_counter()
        report = run_suite(load_suite(path), ResultStore(Path(tmp) / "results"), executor, out=io.StringIO())
        assert len(report.finished) == 4, report.failed
        return time.perf_counter() - started


def run() -> list[Row]:
    from reachbench.execution.ray_executor import RayExecutor

    ray = str(Path(sys.executable).with_name("ray"))
    os.environ.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=secrets.token_hex(32))
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    temp = tempfile.mkdtemp(prefix="rbray", dir="/tmp")
    subprocess.run(
        [
            ray,
            "start",
            "--head",
            "--num-cpus",
            "2",
            "--port",
            str(port),
            "--node-ip-address",
            "127.0.0.1",
            "--include-dashboard=false",
            "--disable-usage-stats",
            "--temp-dir",
            temp,
        ],
        check=True,
        capture_output=True,
    )
    try:
        on_ray = _wall_seconds(RayExecutor(f"127.0.0.1:{port}"))
    finally:
        subprocess.run([ray, "stop", "--force"], capture_output=True)
        shutil.rmtree(temp, ignore_errors=True)
    local = _wall_seconds(LocalProcessExecutor(2))
    return [
        Row("ray_vs_local", "4 runs, Ray cluster (2 CPUs)", on_ray, "s", "cluster already started"),
        Row("ray_vs_local", "4 runs, local pool (--jobs 2)", local, "s"),
        Row("ray_vs_local", "ratio Ray / local", on_ray / local, "x", "< 1: Ray faster"),
    ]
