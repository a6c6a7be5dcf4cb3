import json
import os
import socket
import subprocess
import sys
import sysconfig
import textwrap
import time
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from reachbench.core.config import resolve_run_config
from reachbench.core.contract import EvalResult
from reachbench.core.protocol import EpisodeRecord
from reachbench.execution.single_run import execute_run
from reachbench.runlog.files import ProgressFile, process_alive, process_started, remove_stale_partials
from reachbench.runlog.reader import load_results, read_evaluation_episodes, read_run
from reachbench.runlog.writer import RunLogWriter
from reachbench.store.results_dir import ResultStore


def _config(seed=0):
    return resolve_run_config("oracle", {}, {"horizon": 20}, seed, {"steps": 60}, {"every": 20, "episodes": 3})


def test_stock_mcap_reader_opens_the_log_without_project_code(results_dir):
    path = execute_run(_config(), results_dir)
    script = textwrap.dedent(
        f"""
        import importlib.util, json, sys
        sys.path.append({sysconfig.get_paths()["purelib"]!r})
        assert importlib.util.find_spec("reachbench") is None, "project code is importable"
        from mcap.reader import make_reader
        with open({str(path)!r}, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            schemas = {{s.name: json.loads(s.data) for s in summary.schemas.values()}}
            topics = {{c.id: c.topic for c in summary.channels.values()}}
            counts = {{topics[k]: v for k, v in summary.statistics.channel_message_counts.items()}}
            meta = {{m.name: dict(m.metadata) for m in reader.iter_metadata()}}
            first = next(reader.iter_messages(topics=["/episodes"]))[2]
        print(json.dumps({{"schemas": sorted(schemas), "counts": counts, "meta": meta,
                          "compression": summary.chunk_indexes[0].compression,
                          "first": json.loads(first.data)}}))
        """
    )
    # -S: no site-packages .pth files, so the editable install of the project is invisible.
    out = subprocess.run([sys.executable, "-S", "-c", script], capture_output=True, text=True, check=True, cwd="/")
    found = json.loads(out.stdout)
    assert found["schemas"] == [
        "foxglove.SceneUpdate",
        "reachbench.Episode",
        "reachbench.Evaluation",
        "reachbench.EvaluationEpisode",
        "reachbench.Record",
    ]
    assert found["counts"]["/episodes"] == 3
    assert found["counts"]["/evaluations"] == 4
    assert found["counts"]["/evaluation_episodes"] == 3  # every goal of the last evaluation
    assert found["counts"]["/foxglove/evaluation"] == 4
    assert found["compression"] == "zstd"
    run = found["meta"]["run"]
    config = json.loads(run["config"])
    assert config["algorithm"] == "oracle" and config["env"]["horizon"] == 20
    versions = json.loads(run["provenance"])["versions"]
    assert {"gymnasium-robotics", "mujoco", "pybullet", "torch", "stable-baselines3"} <= set(versions)
    assert "git_commit" in json.loads(run["provenance"])
    assert len(found["first"]["grip"]) == 21


@pytest.mark.slow
def test_every_message_validates_against_the_schema_its_log_embeds(results_dir):
    path = execute_run(_config(), results_dir)
    seen = set()
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            jsonschema.validate(json.loads(message.data), json.loads(schema.data))
            seen.add(channel.topic)
    assert seen == {"/episodes", "/evaluations", "/evaluation_episodes", "/foxglove/evaluation"}


def test_the_last_evaluation_records_each_goals_grip_path(results_dir):
    path = execute_run(_config(), results_dir)
    log, episodes = read_run(path), read_evaluation_episodes(path)
    assert len(log.evaluations) == 4 and "grip" not in log.evaluations.columns  # read_run leaves the paths out
    final = log.evaluations.iloc[-1]
    assert episodes.step.tolist() == [60, 60, 60] and episodes.goal_index.tolist() == [0, 1, 2]
    assert episodes.success.tolist() == final.successes and episodes.reached.tolist() == final.reached
    assert episodes.final_distance.mean() == pytest.approx(final.mean_final_distance)
    assert episodes["return"].mean() == pytest.approx(final.mean_return)
    for row in episodes.itertuples():
        grip = np.asarray(row.grip)
        assert grip.shape == (21, 3)  # reset, then the 20 steps of the horizon
        assert np.linalg.norm(grip[-1] - np.asarray(row.goal)) == pytest.approx(row.final_distance, abs=2e-4)
        # The oracle moves the grip from its start to within the success radius of the goal.
        assert np.linalg.norm(grip[-1] - grip[0]) > 0.01 and row.success
    assert len({tuple(g) for g in episodes.goal}) == 3
    # Written when the log is finished, yet at the last evaluation's log time.
    with open(path, "rb") as stream:
        times = {
            c.topic: m.log_time for _, c, m in make_reader(stream).iter_messages(topics=["/evaluations", "/evaluation_episodes"])
        }
    assert times["/evaluations"] == times["/evaluation_episodes"]


def test_an_unfinished_log_never_looks_finished(results_dir):
    config = _config()
    writer = RunLogWriter(results_dir, config, {})
    grip = np.zeros((2, 3), dtype=np.float32)
    writer.episode(EpisodeRecord(0, "x", 0, 1, 1, -1.0, False, False, 0.1, True, grip, grip))
    assert not writer.final_path.exists() and writer.partial_path.exists()
    writer.abort()
    assert list(results_dir.iterdir()) == []


def test_a_run_in_flight_says_how_far_it_is_and_leaves_nothing_when_it_ends(results_dir, monkeypatch):
    monkeypatch.setattr(ProgressFile, "MIN_INTERVAL_S", 0.0)
    config = _config()
    store = ResultStore(results_dir)
    writer = RunLogWriter(results_dir, config, {})
    grip = np.zeros((2, 3), dtype=np.float32)
    for index, (start, end) in enumerate([(0, 20), (20, 40)]):
        writer.episode(EpisodeRecord(index, "x", start, end, 20, -20.0, False, False, 0.1, True, grip, grip))
    (flight,) = store.in_flight(config.run_id)
    assert (flight.pid, flight.alive) == (os.getpid(), True)
    assert (flight.progress["episodes"], flight.progress["real_steps"], flight.progress["last_evaluation"]) == (2, 40, None)
    writer.evaluation(EvalResult(40, 3, 2 / 3, -10.0, 0.04, [True, True, False], 1.0, [True, True, True], []))
    (flight,) = store.in_flight(config.run_id)
    assert flight.progress["last_evaluation"] == {"step": 40, "success_rate": 2 / 3}
    started = flight.progress["started_at"]
    assert (
        flight.describe(now=started + 600)
        == f"40/60 steps, last evaluation 67% at step 40, 10 min in, pid {os.getpid()}@{socket.gethostname()}"
    )
    assert store.status(config.run_id) == "running"  # a second `run` leaves it to this process
    writer.abort()
    assert store.in_flight(config.run_id) == [] and list(results_dir.iterdir()) == []
    execute_run(config, results_dir)
    assert [p.name for p in results_dir.iterdir()] == [f"{config.run_id}.mcap"]


def test_progress_is_written_at_most_once_a_second_but_at_every_evaluation(results_dir):
    config = _config()
    writer = RunLogWriter(results_dir, config, {})
    grip = np.zeros((2, 3), dtype=np.float32)
    for index in range(50):
        writer.episode(EpisodeRecord(index, "x", index, index + 1, 1, -1.0, False, False, 0.1, True, grip, grip))
    (flight,) = ResultStore(results_dir).in_flight(config.run_id)
    assert flight.progress["episodes"] < 50  # fifty episodes in well under a second: not fifty writes
    writer.evaluation(EvalResult(50, 3, 0.0, -20.0, 0.2, [False] * 3, 0.0, [False] * 3, []))
    (flight,) = ResultStore(results_dir).in_flight(config.run_id)
    assert (flight.progress["episodes"], flight.progress["real_steps"]) == (50, 50)
    writer.abort()


@pytest.mark.slow
def test_loader_combines_runs_into_frames(results_dir):
    for seed in (0, 1):
        execute_run(_config(seed), results_dir)
    results = load_results([results_dir])
    assert sorted(results.runs.seed) == [0, 1]
    assert len(results.episodes) == 6 and len(results.evaluations) == 8
    assert {"run_id", "algorithm", "env.reward", "params.gain", "return", "success"} <= set(results.episodes.columns)
    assert read_run(next(results_dir.glob("*.mcap"))).summary["real_steps"] == 60


def test_a_partial_of_a_killed_but_unreaped_process_is_stale(tmp_path):
    # SIGKILLed workers stay zombies until their new parent reaps them; their partials are stale.
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.time() + 30
    while process_alive(child.pid) and time.time() < deadline:
        time.sleep(0.05)
    try:
        assert Path(f"/proc/{child.pid}/stat").exists(), "the exited child is still a zombie (not reaped)"
        assert not process_alive(child.pid)
        host = socket.gethostname()
        files = {}
        for suffix in (".mcap.partial", ".progress.json"):
            files["stale", suffix] = tmp_path / f"abc.{child.pid}@{host}{suffix}"
            files["live", suffix] = tmp_path / f"abc.{os.getpid()}@{host}{suffix}"
            # On a shared filesystem another host's process with that pid may well be alive.
            files["elsewhere", suffix] = tmp_path / f"abc.{child.pid}@another-{host}{suffix}"
        for path in files.values():
            path.write_text("{}")
        assert {(f.alive, f.pid) for f in ResultStore(tmp_path).in_flight("abc")} == {(None, child.pid), (True, os.getpid())}
        remove_stale_partials(tmp_path, "abc")
        assert {key for key, path in files.items() if path.exists()} == {
            (owner, suffix) for owner in ("live", "elsewhere") for suffix in (".mcap.partial", ".progress.json")
        }
    finally:
        child.wait()


def test_a_live_process_with_the_owners_pid_but_another_start_is_not_the_owner(tmp_path):
    # After a reboot or a container's restart a partial's pid may name a newcomer.
    store = ResultStore(tmp_path)
    owner = f"{os.getpid()}@{socket.gethostname()}"
    partial, progress = (tmp_path / f"abc.{owner}{suffix}" for suffix in (".mcap.partial", ".progress.json"))
    partial.write_bytes(b"")
    assert store.status("abc") == "running"  # no progress file yet: the pid alone decides
    started = process_started(os.getpid())
    assert started is not None
    progress.write_text(json.dumps({"owner_started": started}))
    assert store.status("abc") == "running"
    progress.write_text(json.dumps({"owner_started": started - 1}))
    assert store.in_flight("abc") == [] and store.status("abc") == "missing"
    remove_stale_partials(tmp_path, "abc")
    assert list(tmp_path.iterdir()) == []


def test_a_process_start_is_read_in_ticks_since_boot():
    boot = float(next(line for line in Path("/proc/stat").read_text().splitlines() if line.startswith("btime")).split()[1])
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        started = process_started(child.pid)
        assert started is not None and abs(boot + started / os.sysconf("SC_CLK_TCK") - time.time()) < 3.0
        assert process_started(os.getpid()) < started
    finally:
        child.kill()
        child.wait()


def test_a_progress_file_names_its_owners_start(results_dir):
    writer = RunLogWriter(results_dir, _config(), {})
    (flight,) = ResultStore(results_dir).in_flight(_config().run_id)
    assert flight.progress["owner_started"] == process_started(os.getpid()) and flight.alive
    writer.abort()
