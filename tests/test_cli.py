import subprocess
import sys

import pytest

from harness.cli import main, parse_assignments


def test_parse_assignments_keeps_lists_together():
    assert parse_assignments("her=true,net_arch=[64, 64],goal_selection_strategy=final", "--set") == {
        "her": True, "net_arch": [64, 64], "goal_selection_strategy": "final",
    }


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "sac"], r"unknown algorithm 'sac' \(available: ddpg, .*oracle, random, td3"),
        (["--algo", "td3", "--set", "colour=red"], r"unknown key 'colour' \(allowed: "),
        (["--algo", "td3", "--set", "batch_size=big"], r"key 'batch_size'.*got 'big'"),
        (["--algo", "td3", "--env", "reward=shaped"], r"env: key 'reward'.*'sparse' or 'dense'"),
        (["--algo", "td3", "--env", "sim=bullet"], r"unknown simulator 'bullet'"),
        (["--algo", "td3", "--steps", "-5"], r"--steps must be a positive"),
        (["--algo", "td3", "--set", "her"], r"expected KEY=VALUE"),
        (["--algo", "td3", "--jobs", "2", "--profile", "quick"], r"run: --profile, --jobs apply to suite files only"),
        (["suites/smoke.yaml", "--seed", "3", "--eval-every", "5"], r"run: --seed, --steps, --eval-every describe a single run"),
    ],
)
def test_bad_inputs_give_one_line_errors(capsys, argv, message, tmp_path):
    args = ["run", *argv, "--out", str(tmp_path)]
    if "--steps" not in argv:
        args += ["--steps", "10"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("reachbench: error: ") and err.count("\n") == 1
    import re

    assert re.search(message, err), err


def test_cli_error_has_no_traceback_and_exits_nonzero():
    proc = subprocess.run(
        [sys.executable, "-m", "harness.cli", "run", "--algo", "nope", "--steps", "5"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown algorithm 'nope'" in proc.stderr


def test_single_run_prints_where_the_log_went(capsys, tmp_path):
    assert main(["run", "--algo", "oracle", "--steps", "50", "--eval-every", "0", "--eval-episodes", "2", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "final evaluation success 1.00" in out
    assert f"log: {tmp_path}" in out and out.strip().endswith(".mcap")


def test_single_run_dry_run_runs_nothing_and_a_done_run_is_not_redone(capsys, tmp_path):
    argv = ["run", "--algo", "oracle", "--steps", "50", "--eval-every", "0", "--eval-episodes", "2", "--out", str(tmp_path), "--quiet"]
    assert main([*argv, "--dry-run"]) == 0
    assert "missing" in capsys.readouterr().out and not list(tmp_path.iterdir())
    assert main(argv) == 0
    log = next(tmp_path.glob("*.mcap"))
    before = log.stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "already done" in out and "final evaluation success 1.00" in out
    assert log.stat().st_mtime_ns == before and len(list(tmp_path.iterdir())) == 1


def test_algorithms_lists_fields_and_defaults(capsys):
    assert main(["algorithms"]) == 0
    out = capsys.readouterr().out
    assert "td3:" in out and "her: bool = False" in out and "gain: float = 10.0" in out
