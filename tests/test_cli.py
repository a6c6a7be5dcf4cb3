import argparse
import os
import re
import subprocess
import sys
from importlib.metadata import version

import pytest

from reachbench.cli.main import main, parse_assignments


def test_parse_assignments_keeps_lists_together():
    assert parse_assignments("her=true,net_arch=[64, 64],goal_selection_strategy=final", "--set") == {
        "her": True,
        "net_arch": [64, 64],
        "goal_selection_strategy": "final",
    }


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "sac"], r"unknown algorithm 'sac' \(available: ddpg, .*oracle, .*random, td3"),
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
    args = ["run", *argv, "--results", str(tmp_path)]
    if "--steps" not in argv:
        args += ["--steps", "10"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("reachbench: error: ") and err.count("\n") == 1
    assert re.search(message, err), err


@pytest.mark.slow
def test_cli_error_has_no_traceback_and_exits_nonzero():
    proc = subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", "run", "--algo", "nope", "--steps", "5"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown algorithm 'nope'" in proc.stderr


@pytest.mark.slow
def test_single_run_prints_where_the_log_went(capsys, tmp_path):
    assert (
        main(
            [
                "run",
                "--algo",
                "oracle",
                "--steps",
                "50",
                "--eval-every",
                "0",
                "--eval-episodes",
                "2",
                "--results",
                str(tmp_path),
                "--quiet",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "final evaluation success 1.00" in out
    assert f"log: {tmp_path}" in out and out.strip().endswith(".mcap")


@pytest.mark.slow
def test_single_run_dry_run_runs_nothing_and_a_done_run_is_not_redone(capsys, tmp_path):
    argv = [
        "run",
        "--algo",
        "oracle",
        "--steps",
        "50",
        "--eval-every",
        "0",
        "--eval-episodes",
        "2",
        "--results",
        str(tmp_path),
        "--quiet",
    ]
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
    # Choices are listed, and a summary that wraps over source lines is printed whole.
    assert "device: Literal['cpu', 'cuda', 'auto'] = 'cpu'" in out
    assert "mbmf-mpc: Alg. 2: each while-iteration refits T_phi" in out and "made from the same batch." in out


def _subcommands():
    from reachbench.cli.main import build_parser

    parser = build_parser()
    (choices,) = [a.choices for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return choices


@pytest.mark.slow
def test_version_names_the_package_version_and_the_commit():
    proc = subprocess.run([sys.executable, "-m", "reachbench.cli.main", "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    expected = rf"^reachbench {re.escape(version('reachbench'))} \(commit [0-9a-f]{{40}}(\+dirty)?\)$"
    assert re.match(expected, proc.stdout.strip()), proc.stdout


def test_every_subcommand_has_a_description_in_its_help(capsys):
    subcommands = _subcommands()
    assert set(subcommands) >= {"run", "status", "report", "tune", "tune-report", "new-algorithm", "algorithms"}
    for name, subparser in subcommands.items():
        assert subparser.description and len(subparser.description) > 40, name
        with pytest.raises(SystemExit) as exit_info:
            main([name, "--help"])
        assert exit_info.value.code == 0
        help_text = " ".join(capsys.readouterr().out.split())
        assert " ".join(subparser.description.split()) in help_text, name


@pytest.mark.parametrize("command", ["run", "status", "report", "tune", "tune-report"])
def test_every_command_on_run_logs_takes_results_and_out_is_for_outputs_only(command, capsys):
    subparser = _subcommands()[command]
    flags = {flag: action for action in subparser._actions for flag in action.option_strings}
    assert flags["--results"].default == "results"
    if "--out" in flags and flags["--out"].dest == "results":  # run, status: the old spelling, hidden
        assert flags["--out"].help == argparse.SUPPRESS
    with pytest.raises(SystemExit):
        main([command, "--help"])
    help_text = capsys.readouterr().out
    assert "--results" in help_text
    assert ("--out" in help_text) == (command in ("report", "tune-report"))


@pytest.mark.slow
def test_the_old_out_flag_of_run_and_status_still_works_with_a_warning(capsys, tmp_path):
    argv = ["--algo", "oracle", "--steps", "20", "--eval-every", "0", "--eval-episodes", "1", "--quiet"]
    assert main(["run", *argv, "--out", str(tmp_path)]) == 0
    assert "reachbench run --out is deprecated; use --results" in capsys.readouterr().err
    assert len(list(tmp_path.glob("*.mcap"))) == 1
    assert main(["status", "suites/smoke.yaml", "--out", str(tmp_path)]) == 0
    assert "reachbench status --out is deprecated" in capsys.readouterr().err


def test_status_shows_a_run_in_flight_with_how_far_it_is(tmp_path, capsys):
    import json
    import os
    import socket

    from reachbench.core.suite import load_suite

    suite_path = tmp_path / "s.yaml"
    suite_path.write_text(
        "name: s\nalgorithms: [{name: oracle}]\nenv: {horizon: 25}\nseeds: [0, 1, 2]\n"
        "budget: {episodes: 8}\nevaluation: {every: 50, episodes: 2}\n"
    )
    results = tmp_path / "r"
    results.mkdir()
    running, crashed, _ = (run.run_id for run in load_suite(suite_path).runs)
    owner = f"{os.getpid()}@{socket.gethostname()}"
    (results / f"{running}.{owner}.mcap.partial").write_bytes(b"")
    (results / f"{running}.{owner}.progress.json").write_text(
        json.dumps({"budget_episodes": 8, "budget_steps": None, "episodes": 3, "real_steps": 75, "last_evaluation": None})
    )
    (results / f"{crashed}.999999999@{socket.gethostname()}.mcap.partial").write_bytes(b"")  # no such process
    assert main(["status", str(suite_path), "--results", str(results)]) == 0
    out = capsys.readouterr().out
    assert re.search(rf"running  {running} .* 8 episodes  \[3/8 episodes, pid {owner}\]", out), out
    assert re.search(rf"missing  {crashed} .* 8 episodes\n", out), out
    assert "0 done, 1 running, 2 missing, 0 failed" in out


@pytest.mark.slow
def test_run_leaves_a_run_that_another_live_process_of_this_host_runs_to_it(tmp_path, capsys):
    import os
    import socket

    from reachbench.cli.main import TIME_LIMIT_EXIT
    from reachbench.core.config import resolve_run_config
    from reachbench.core.suite import load_suite

    suite_path = tmp_path / "s.yaml"
    suite_path.write_text(
        "name: s\nalgorithms: [{name: oracle}]\nenv: {horizon: 25}\nseeds: [0, 1]\n"
        "budget: {episodes: 2}\nevaluation: {every: 0, episodes: 1}\n"
    )
    results = tmp_path / "r"
    results.mkdir()
    busy, free = (run.run_id for run in load_suite(suite_path).runs)
    owner = f"{os.getpid()}@{socket.gethostname()}"  # this test's process: alive, and not the runner
    partial = results / f"{busy}.{owner}.mcap.partial"
    partial.write_bytes(b"")
    assert main(["run", str(suite_path), "--results", str(results), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"running  {busy}" in out and "of 1 missing run(s)" in out, out
    # --retry-failed would start only failed runs: the one in flight has not failed.
    assert main(["run", str(suite_path), "--results", str(results), "--retry-failed", "--quiet"]) == 0
    assert "s: nothing to run\n" in capsys.readouterr().out
    assert main(["run", str(suite_path), "--results", str(results), "--jobs", "1", "--quiet"]) == TIME_LIMIT_EXIT
    out = capsys.readouterr().out
    assert "2 runs; 0 already done, 1 running in another process, 0 failed before, 1 to run" in out, out
    assert f"left to pid {owner}: {busy}" in out and "1 run(s) left to the other process" in out
    assert sorted(p.name for p in results.glob("*.mcap")) == [f"{free}.mcap"] and partial.exists()
    # Once its owner is gone the run is missing again, and the next `run` does it.
    partial.rename(results / f"{busy}.999999999@{socket.gethostname()}.mcap.partial")
    assert main(["run", str(suite_path), "--results", str(results), "--jobs", "1", "--quiet"]) == 0
    assert len(list(results.glob("*.mcap"))) == 2
    single = resolve_run_config(
        algorithm="oracle",
        params={},
        env={},
        seed=0,
        budget={"steps": 20},
        evaluation={"every": 0, "episodes": 1},
        where="run",
    )
    (results / f"{single.run_id}.{owner}.mcap.partial").write_bytes(b"")
    argv = ["run", "--algo", "oracle", "--steps", "20", "--eval-every", "0", "--eval-episodes", "1", "--results", str(results)]
    assert main([*argv, "--dry-run"]) == 0
    assert f"running  {single.run_id}" in capsys.readouterr().out
    assert main(argv) == TIME_LIMIT_EXIT
    assert f"is being run by pid {owner} on this host: left to it" in capsys.readouterr().err
    assert not (results / f"{single.run_id}.mcap").exists()


@pytest.mark.slow
def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    # `reachbench status | head -1`: the pipe closes while status is still printing.
    read_end, write_end = os.pipe()
    os.close(read_end)
    proc = subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", "status", "suites/smoke.yaml", "--results", str(tmp_path)],
        stdout=write_end,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )
    os.close(write_end)
    assert proc.returncode == 141
    assert proc.stderr == ""


OUTPUT_DIRECTORY_COMMANDS = {  # command line (PATH for the directory flag's value) -> the flag
    "run --results": (["run", "--algo", "oracle", "--steps", "20", "--results", "PATH"], "--results"),
    "run suites --results": (["run", "suites/smoke.yaml", "--results", "PATH"], "--results"),
    "status --results": (["status", "suites/smoke.yaml", "--results", "PATH"], "--results"),
    "report --results": (["report", "suites/smoke.yaml", "--results", "PATH"], "--results"),
    "report --out": (["report", "suites/smoke.yaml", "--out", "PATH"], "--out"),
    "tune --results": (["tune", "study.yaml", "--results", "PATH"], "--results"),
    "tune-report --results": (["tune-report", "study.yaml", "--results", "PATH"], "--results"),
    "tune-report --out": (["tune-report", "study.yaml", "--out", "PATH"], "--out"),
    "new-algorithm --dir": (["new-algorithm", "my-algo", "--dir", "PATH"], "--dir"),
}


@pytest.mark.parametrize("command", OUTPUT_DIRECTORY_COMMANDS)
def test_a_file_where_a_directory_goes_is_one_line_naming_it(command, tmp_path, capsys):
    argv, flag = OUTPUT_DIRECTORY_COMMANDS[command]
    taken = tmp_path / "results.txt"
    taken.write_text("a file, not a directory")
    assert main([str(taken) if arg == "PATH" else arg for arg in argv]) == 2
    assert capsys.readouterr().err == f"reachbench: error: {flag} {taken}: exists and is not a directory\n"
    below = taken / "results"  # a directory under a file
    assert main([str(below) if arg == "PATH" else arg for arg in argv]) == 2
    assert capsys.readouterr().err == f"reachbench: error: {flag} {below}: {taken} is a file, not a directory\n"
    assert taken.read_text() == "a file, not a directory"


def test_the_deprecated_out_of_run_names_the_results_flag(tmp_path, capsys):
    taken = tmp_path / "results.txt"
    taken.write_text("")
    assert main(["run", "--algo", "oracle", "--steps", "20", "--out", str(taken)]) == 2
    assert capsys.readouterr().err.endswith(f"reachbench: error: --results {taken}: exists and is not a directory\n")
