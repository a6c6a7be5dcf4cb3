"""The Ray executor against a real local Ray cluster (`ray start --head` on loopback)."""

import hashlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from reachbench.cli.main import main
from reachbench.core.errors import ReachbenchError
from reachbench.execution.ray_executor import RayExecutor
from reachbench.runlog.reader import read_run

REPO = Path(__file__).resolve().parent.parent
RAY = Path(sys.executable).with_name("ray")


# Ray's token authentication, as a secured cluster would run it: the cluster and every
# driver share one token.
RAY_ENV = {**os.environ, "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": secrets.token_hex(32)}


def reachbench(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=RAY_ENV,
    )


@pytest.fixture(scope="module")
def ray_address():
    pytest.importorskip("ray", reason="Ray is an optional extra; requirements.lock installs it for the tests")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    temp = tempfile.mkdtemp(prefix="rbray", dir="/tmp")  # Ray's socket paths must stay short
    subprocess.run(
        [
            RAY,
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
        timeout=180,
        env=RAY_ENV,
    )
    try:
        yield f"127.0.0.1:{port}"
    finally:
        subprocess.run([RAY, "stop", "--force"], capture_output=True, timeout=120, env=RAY_ENV)
        shutil.rmtree(temp, ignore_errors=True)


COLUMNS = ["index", "actor", "length", "return", "success", "final_distance", "end_step"]


@pytest.mark.slow
def test_smoke_suite_on_ray_matches_the_local_executor(tmp_path, ray_address):
    suite = REPO / "suites/smoke.yaml"
    on_ray, local = tmp_path / "ray", tmp_path / "local"
    ray_run = reachbench("run", suite, "--profile", "quick", "--executor", "ray", "--address", ray_address, "--results", on_ray)
    assert ray_run.returncode == 0, ray_run.stdout + ray_run.stderr
    assert "4 finished, 0 failed" in ray_run.stdout
    assert reachbench("run", suite, "--profile", "quick", "--jobs", "2", "--results", local).returncode == 0
    names = sorted(p.name for p in on_ray.glob("*.mcap"))
    assert names == sorted(p.name for p in local.glob("*.mcap")) and len(names) == 4
    for name in names:
        a, b = read_run(on_ray / name), read_run(local / name)
        assert a.episodes[COLUMNS].equals(b.episodes[COLUMNS])
        assert a.evaluations[["step", "success_rate", "mean_return"]].equals(
            b.evaluations[["step", "success_rate", "mean_return"]]
        )
    again = reachbench("run", suite, "--profile", "quick", "--executor", "ray", "--address", ray_address, "--results", on_ray)
    assert "nothing to run" in again.stdout


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
def test_killing_a_ray_worker_mid_run_retries_it_and_damages_no_log(tmp_path, ray_address):
    spec = {
        "name": "kill",
        "algorithms": [{"name": "random"}],
        "env": {"horizon": 50},
        "seeds": [0],
        "budget": {"steps": 200},
        "evaluation": {"every": 0, "episodes": 2},
    }
    suite = tmp_path / "kill.yaml"
    suite.write_text(yaml.safe_dump(spec))
    out = tmp_path / "results"
    assert reachbench("run", suite, "--executor", "ray", "--address", ray_address, "--results", out).returncode == 0
    finished = {p.name: _digest(p) for p in out.glob("*.mcap")}
    spec.update(seeds=[0, 1, 2], budget={"steps": 6000})
    suite.write_text(yaml.safe_dump(spec))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "reachbench.cli.main",
            "run",
            str(suite),
            "--executor",
            "ray",
            "--address",
            ray_address,
            "--results",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=RAY_ENV,
    )
    killed = None
    deadline = time.time() + 180
    while killed is None and time.time() < deadline and proc.poll() is None:
        found = subprocess.run(["pgrep", "-f", "ray::run_on_node"], capture_output=True, text=True).stdout.split()
        for pid in map(int, found):
            # Ray titles a worker with the task's name only while it executes one (else
            # ray::IDLE); a 6,000-step run lasts many seconds, so the kill lands inside it.
            if _title(pid).startswith("ray::run_on_node"):
                os.kill(pid, signal.SIGKILL)
                killed = pid
                break
        time.sleep(0.2)
    stdout, stderr = proc.communicate(timeout=600)
    assert killed is not None, "no Ray worker was seen running a task"
    # The worker died in the middle of a run (its process title names the task only while it
    # executes one); Ray retried that run, so every run finished.
    assert proc.returncode == 0, stdout + stderr
    assert "3 finished, 0 failed" in stdout
    assert len(list(out.glob("*.mcap"))) == 4
    assert not list(out.glob("*.partial"))
    assert {name: _digest(out / name) for name in finished} == finished
    for path in out.glob("*.mcap"):
        assert read_run(path).summary["real_steps"] in (200, 6000)


@pytest.mark.slow
def test_a_killed_ray_task_resumes_from_the_snapshot_it_shipped_to_the_driver(tmp_path, ray_address):
    spec = {
        "name": "resume",
        "algorithms": [{"name": "random"}],
        "env": {"horizon": 50},
        "seeds": [0],
        "budget": {"steps": 6000},
        "evaluation": {"every": 500, "episodes": 2},
    }
    suite = tmp_path / "resume.yaml"
    suite.write_text(yaml.safe_dump(spec))
    out, local = tmp_path / "results", tmp_path / "local"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "reachbench.cli.main",
            "run",
            str(suite),
            "--executor",
            "ray",
            "--address",
            ray_address,
            "--results",
            str(out),
            "--checkpoint-every",
            "0.000001",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=RAY_ENV,
    )
    killed = None
    # Generous: Ray's workers start slowly on a loaded machine; the loop ends at the first kill.
    deadline = time.time() + 480
    while killed is None and time.time() < deadline and proc.poll() is None:
        # The driver holds a copy of the task's snapshot: the node's own copy can go.
        if list(out.glob("*.snapshot")):
            for pid in map(
                int, subprocess.run(["pgrep", "-f", "ray::run_on_node"], capture_output=True, text=True).stdout.split()
            ):
                if _title(pid).startswith("ray::run_on_node"):
                    os.kill(pid, signal.SIGKILL)
                    killed = pid
                    break
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=600)
    assert killed is not None, "no snapshot reached the driver while a Ray worker ran the task"
    assert proc.returncode == 0, stdout + stderr
    assert "1 finished, 0 failed" in stdout
    assert not list(out.glob("*.snapshot*")), "a finished run's snapshot is removed"
    assert reachbench("run", suite, "--jobs", "1", "--results", local, "--checkpoint-every", "0").returncode == 0
    (resumed,), (whole,) = list(out.glob("*.mcap")), list(local.glob("*.mcap"))
    a, b = read_run(resumed), read_run(whole)
    resumed_from = json.loads(a.meta["resumed_from_steps"])
    assert len(resumed_from) == 1 and 0 < resumed_from[0] < 6000
    assert a.episodes.equals(b.episodes) and a.evaluations.equals(b.evaluations)


def _title(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def test_without_ray_the_flag_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    assert main(["run", str(REPO / "suites/smoke.yaml"), "--executor", "ray", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "needs Ray, which is not installed" in err and "pip install 'reachbench[ray]'" in err


@pytest.mark.slow
def test_the_ray_executor_refuses_to_hold_runs_back_before_it_connects(monkeypatch, tmp_path):
    # --time-limit is refused at the CLI; a caller of the executor itself gets the same answer.
    class NoCluster:
        def init(self, **_):
            raise AssertionError("connected to a cluster before refusing")

    monkeypatch.setattr("reachbench.execution.ray_executor._import_ray", lambda: NoCluster())
    executor = RayExecutor()
    outcomes = []
    with pytest.raises(ReachbenchError, match="cannot hold runs back"):
        executor.run([], tmp_path, outcomes.append, admit=lambda task: True)
    assert outcomes == [] and list(tmp_path.iterdir()) == []
