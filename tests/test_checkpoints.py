"""Snapshots and resuming: a run interrupted twice and resumed each time from its last
snapshot ends with the log of a run never interrupted (wall times aside)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from reachbench.core.config import resolve_run_config
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run
from reachbench.store.snapshot import MAGIC, read_header, snapshot_path

# Every evaluation mark is followed by a snapshot at the next episode start.
EVERY_MARK = 1e-9
WALL_KEYS = {"wall_seconds", "real_steps_per_second", "peak_rss_mb", "second_half_seconds"}

FAST_MODEL = {"candidates": 32, "plan_horizon": 3, "model_steps": 30, "model_hidden": [16, 16], "warmup_steps": 40}
FAST_TD3 = {"net_arch": [16, 16], "batch_size": 16, "learning_starts": 16, "updates_per_step": 1}


class Killed(Exception):
    """Stands in for a SIGKILL: the attempt stops where it is, its snapshot stays."""


def _kill_at(step: int):
    def hook(real_steps: int) -> None:
        if real_steps >= step:
            raise Killed(f"killed at real step {real_steps}")

    return hook


def run_with_interruptions(config, results: Path, kills: tuple[int, ...]) -> tuple[Path, list[int]]:
    """Kill the run at each of the real steps `kills` (each attempt resuming from the last
    snapshot of the one before), then let it finish; returns its log and the steps resumed from."""
    resumed_from = []
    for step in kills:
        path = snapshot_path(results, config.run_id)
        if path.exists():
            resumed_from.append(read_header(path)["real_steps"])
        with pytest.raises(Killed):
            execute_run(config, results, on_steps=_kill_at(step), checkpoint_every=EVERY_MARK)
        assert snapshot_path(results, config.run_id).exists(), f"no snapshot before the kill at step {step}"
    resumed_from.append(read_header(snapshot_path(results, config.run_id))["real_steps"])
    log = execute_run(config, results, checkpoint_every=EVERY_MARK)
    assert not snapshot_path(results, config.run_id).exists(), "a finished run's snapshot is removed"
    assert json.loads(read_run(log).meta["resumed_from_steps"]) == resumed_from
    return log, resumed_from


def assert_same_log(resumed: Path, uninterrupted: Path) -> None:
    a, b = read_run(resumed), read_run(uninterrupted)
    pd.testing.assert_frame_equal(a.episodes, b.episodes)
    pd.testing.assert_frame_equal(a.evaluations, b.evaluations)
    pd.testing.assert_frame_equal(a.losses, b.losses)
    pd.testing.assert_frame_equal(a.model, b.model)
    assert {k: v for k, v in a.summary.items() if k not in WALL_KEYS} == {
        k: v for k, v in b.summary.items() if k not in WALL_KEYS
    }
    assert a.config == b.config and a.meta["run_id"] == b.meta["run_id"]


CASES = {
    "mf-td3": ("mf-td3", {**FAST_TD3, "her": True}, {"horizon": 20}, 200, 40, (70, 150)),
    "mbmf-mpc": (
        "mbmf-mpc",
        {**FAST_MODEL, **FAST_TD3, "virtual_updates": 1, "gate_threshold": 10.0, "her": True},
        {"horizon": 20, "reward": "dense"},
        200,
        40,
        (90, 150),
    ),
    "virtual": (
        "virtual",
        {**FAST_MODEL, **FAST_TD3, "virtual_episodes": 1, "gate_threshold": 10.0},
        {"horizon": 20},
        200,
        40,
        (90, 150),
    ),
    "mbmf-mppi": (
        "mbmf-mppi",
        {**FAST_MODEL, **FAST_TD3, "samples": 16, "virtual_updates": 1, "gate_threshold": 10.0},
        {"horizon": 20, "reward": "dense"},
        160,
        40,
        (70, 130),
    ),
    "mpc": ("mpc", {**FAST_MODEL, "task": "reach-break"}, {"horizon": 20, "reward": "dense"}, 200, 40, (90, 150)),
    "planner-bench": (
        "planner-bench",
        {
            "data_steps": 200,
            "model_hidden": [16, 16],
            "model_steps": 40,
            "model_batch_size": 32,
            "plan_horizon": 3,
            "samples": 16,
            "prior": "td3",
            "td3_updates": 20,
            "net_arch": [16, 16],
            "batch_size": 16,
        },
        {"horizon": 20},
        200,
        40,
        (70, 150),
    ),
    # learning_starts past the first snapshot: the random actions' generator is saved too.
    "td3-her": (
        "td3",
        {"her": True, "net_arch": [16, 16], "batch_size": 16, "learning_starts": 60},
        {"horizon": 20},
        200,
        40,
        (70, 150),
    ),
    # VecNormalize's running statistics are part of the snapshot.
    "td3-her-normalize": (
        "td3",
        {"her": True, "normalize": True, "net_arch": [16, 16], "batch_size": 16, "learning_starts": 60},
        {"horizon": 20},
        200,
        40,
        (70, 150),
    ),
}


def _config(name: str):
    algorithm, params, env, steps, every, _ = CASES[name]
    return resolve_run_config(algorithm, params, env, 0, {"steps": steps}, {"every": every, "episodes": 3})


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_a_run_interrupted_twice_ends_with_the_uninterrupted_log(name, tmp_path):
    config = _config(name)
    reference = execute_run(config, tmp_path / "once", checkpoint_every=None)
    log, resumed_from = run_with_interruptions(config, tmp_path / "twice", CASES[name][-1])
    assert len(resumed_from) == 2 and 0 < resumed_from[0] < resumed_from[1] < config.budget.steps
    assert_same_log(log, reference)


# ---- refused snapshots ----------------------------------------------------------------


def _interrupted_once(tmp_path: Path, name: str = "mf-td3"):
    config = _config(name)
    results = tmp_path / "results"
    with pytest.raises(Killed):
        execute_run(config, results, on_steps=_kill_at(70), checkpoint_every=EVERY_MARK)
    return config, results, snapshot_path(results, config.run_id)


def _rewrite_header(path: Path, **changes) -> None:
    data = path.read_bytes()
    line_end = data.index(b"\n", len(MAGIC))
    header = {**json.loads(data[len(MAGIC) : line_end]), **changes}
    path.write_bytes(MAGIC + json.dumps(header).encode() + data[line_end:])


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip_a_payload_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[-100] ^= 0xFF
    path.write_bytes(bytes(data))


def _garbage(path: Path) -> None:
    path.write_bytes(b"\x00" * 64)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (_truncate, "truncated"),
        (_flip_a_payload_byte, "damaged (its payload does not match the header's sha256)"),
        (_garbage, "not a reachbench snapshot"),
        (lambda path: _rewrite_header(path, code_version="0123abcd"), "made with code_version '0123abcd', this run has"),
        (lambda path: _rewrite_header(path, config_sha256="f" * 64), "made with config_sha256 'fff"),
    ],
)
def test_a_damaged_or_foreign_snapshot_is_refused_and_the_run_starts_from_zero(damage, reason, tmp_path, capsys):
    config, results, path = _interrupted_once(tmp_path)
    damage(path)
    capsys.readouterr()
    log = execute_run(config, results, checkpoint_every=None)
    err = capsys.readouterr().err
    refusals = [line for line in err.splitlines() if "snapshot refused" in line]
    assert len(refusals) == 1 and reason in refusals[0] and path.name in refusals[0], err
    assert "resuming" not in err
    assert_same_log(log, execute_run(config, tmp_path / "once", checkpoint_every=None))
    assert not path.exists()


@pytest.mark.slow
def test_the_snapshot_of_another_run_is_refused_naming_the_run_ids(tmp_path, capsys):
    config, results, path = _interrupted_once(tmp_path)
    other = resolve_run_config(
        "mf-td3", {**FAST_TD3, "her": False}, {"horizon": 20}, 0, {"steps": 200}, {"every": 40, "episodes": 3}
    )
    path.rename(snapshot_path(results, other.run_id))
    execute_run(other, results, checkpoint_every=None)
    err = capsys.readouterr().err
    assert f"made with run_id '{config.run_id}', this run has '{other.run_id}'" in err


def test_a_write_killed_before_its_rename_leaves_the_previous_snapshot_whole(tmp_path, monkeypatch):
    from reachbench.store import snapshot

    path = tmp_path / "run.snapshot"
    snapshot.write_snapshot(path, {"run_id": "a"}, {"value": 1})

    def killed(*_):
        raise KeyboardInterrupt

    monkeypatch.setattr(snapshot.os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        snapshot.write_snapshot(path, {"run_id": "a"}, {"value": 2})
    assert snapshot.load_snapshot(path, {"run_id": "a"}).state == {"value": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["run.snapshot"]


# ---- the command line: status, resuming in a fresh process --------------------------


@pytest.mark.slow
def test_status_shows_the_snapshot_and_run_resumes_from_it_in_a_fresh_process(tmp_path, capsys):
    import yaml

    from reachbench.cli.main import main
    from reachbench.core.suite import load_suite

    _, params, env, steps, every, _ = CASES["mf-td3"]
    suite_file = tmp_path / "tiny.yaml"
    suite_file.write_text(
        yaml.safe_dump(
            {
                "name": "tiny",
                "algorithms": [{"name": "mf-td3", "params": params}],
                "env": env,
                "seeds": [0],
                "budget": {"steps": steps},
                "evaluation": {"every": every, "episodes": 3},
            }
        )
    )
    config = load_suite(suite_file).runs[0].config
    results = tmp_path / "results"
    with pytest.raises(Killed):
        execute_run(config, results, on_steps=_kill_at(70), checkpoint_every=EVERY_MARK)
    at = read_header(snapshot_path(results, config.run_id))["real_steps"]
    capsys.readouterr()
    assert main(["status", str(suite_file), "--results", str(results)]) == 0
    assert f"snapshot at step {at}, episode {at // 20}: `run` resumes from it" in capsys.readouterr().out
    # A resumed attempt reports the snapshot's steps at once (the suite's bar starts there).
    reported: list[int] = []

    def report_then_kill(real_steps: int) -> None:
        reported.append(real_steps)
        raise Killed

    with pytest.raises(Killed):
        execute_run(config, results, on_steps=report_then_kill, checkpoint_every=EVERY_MARK)
    assert reported == [at]
    assert (
        main(["run", str(suite_file), "--results", str(results), "--jobs", "1", "--quiet", "--checkpoint-every", "0.000001"]) == 0
    )
    assert_same_log(results / f"{config.run_id}.mcap", execute_run(config, tmp_path / "once", checkpoint_every=None))
    assert not list(results.glob("*.snapshot*"))


def test_checkpoint_every_takes_seconds_or_durations_and_zero_turns_it_off():
    from reachbench.cli.main import build_parser
    from reachbench.execution.checkpoint import parse_checkpoint_every

    assert parse_checkpoint_every("300") == 300.0 and parse_checkpoint_every("5m") == 300.0
    assert parse_checkpoint_every("0.5") == 0.5 and parse_checkpoint_every("0") is None
    assert build_parser().parse_args(["run", "x.yaml"]).checkpoint_every == 300.0
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "x.yaml", "--checkpoint-every", "soon"])


def test_a_snapshot_is_due_at_the_first_evaluation_mark_after_the_period(tmp_path, monkeypatch):
    from reachbench.execution import checkpoint

    now = [0.0]
    monkeypatch.setattr(checkpoint.time, "monotonic", lambda: now[0])
    written = []
    every = checkpoint.Checkpointer(
        tmp_path / "r.snapshot",
        {"run_id": "r"},
        300.0,
        lambda: {"x": 1},
        lambda: {},
        on_snapshot=lambda _, n: written.append(now[0]),
    )
    for t, mark in [(100, True), (200, False), (310, False), (320, True), (330, False), (500, True), (640, True)]:
        now[0] = t
        if mark:
            every.evaluation_mark()
        every.safe_point()
    # 310: the period has passed but no mark since; 500: a mark, but only 180 s after 320.
    assert written == [320, 640]
    never = checkpoint.Checkpointer(tmp_path / "n.snapshot", {}, None, lambda: {"x": 1}, lambda: {})
    now[0] = 10_000
    never.evaluation_mark()
    never.safe_point()
    assert never.written == 0 and not (tmp_path / "n.snapshot").exists()


@pytest.mark.slow
def test_a_snapshot_whose_state_does_not_fit_the_algorithm_is_refused(tmp_path, capsys):
    import torch

    from reachbench.store.snapshot import load_snapshot, write_snapshot

    config, results, path = _interrupted_once(tmp_path)
    snapshot = load_snapshot(path, {})
    state = snapshot.state
    state["algorithm"]["agent"]["td3"]["actor"] = {"0.weight": torch.zeros(1)}
    header = {k: v for k, v in snapshot.header.items() if not k.startswith("payload_")}
    write_snapshot(path, header, state)
    capsys.readouterr()
    log = execute_run(config, results, checkpoint_every=None)
    err = capsys.readouterr().err
    assert "snapshot refused" in err and "does not fit this run's objects (RuntimeError" in err, err
    assert_same_log(log, execute_run(config, tmp_path / "once", checkpoint_every=None))
