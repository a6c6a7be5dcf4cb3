import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from reachbench.cli.main import main
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.runlog.reader import read_run

REPO = Path(__file__).resolve().parent.parent


def write_suite(tmp_path, name="s", **overrides):
    suite = {
        "name": name,
        "algorithms": [{"name": "oracle"}, {"name": "random"}],
        "env": {"reward": ["sparse", "dense"], "horizon": 20},
        "seeds": [0, 1],
        "budget": {"steps": 40},
        "evaluation": {"every": 0, "episodes": 2},
        "profiles": {"quick": {"seeds": [0], "budget": {"steps": 20}}},
    }
    suite.update(overrides)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path


def test_grid_expansion_with_axes_exclude_include_and_profiles(tmp_path):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "oracle", "axes": {"gain": [5.0, 10.0]}}, {"name": "random", "label": "rnd"}],
        exclude=[{"label": "rnd", "env.reward": "dense"}],
        include=[{"algorithm": {"name": "random", "label": "rnd"}, "env": {"reward": "dense"}, "seed": 7}],
    )
    suite = load_suite(path)
    labels = sorted((r.label, r.config.env.reward, r.config.seed) for r in suite.runs)
    assert len(suite.runs) == 2 * 2 * 2 + 2 + 1
    assert ("oracle", "dense", 1) in labels and {r.title for r in suite.runs} >= {"oracle gain=5.0", "oracle gain=10.0"}
    assert [label for label in labels if label[0] == "rnd"] == [("rnd", "dense", 7), ("rnd", "sparse", 0), ("rnd", "sparse", 1)]
    assert all(r.config.env.horizon == 20 for r in suite.runs)
    quick = load_suite(path, "quick")
    assert {r.config.seed for r in quick.runs} == {0, 7} and quick.runs[0].config.budget.steps == 20
    assert len({r.run_id for r in suite.runs}) == len(suite.runs)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"colour": "red"}, r"s\.yaml: unknown key 'colour' \(allowed: name, description, algorithms"),
        ({"algorithms": [{"name": "sac"}]}, r"s\.yaml: algorithms\[0\]: unknown algorithm 'sac' \(available: "),
        (
            {"algorithms": [{"name": "oracle", "params": {"gain": "high"}}]},
            r"algorithms\[0\]: algorithm 'oracle' params: key 'gain'",
        ),
        ({"seeds": "zero"}, r"s\.yaml: key 'seeds': .*list"),
        ({"seeds": []}, r"s\.yaml: key 'seeds'"),
        ({"env": {"reward": []}}, r"s\.yaml: key 'env': axis 'reward' is empty"),
        ({"env": {"reward": "shaped"}}, r"s\.yaml: env: key 'reward'"),
        ({"budget": {"stepz": 5}}, r"unknown key 'budget\.stepz' \(allowed: steps, episodes\)"),
        (
            {"algorithms": [{"name": "oracle", "params": {"gain": 1.0}, "axes": {"gain": []}}]},
            r"key 'algorithms\[0\]\.axes': axis 'gain' is empty",
        ),
        ({"profiles": {"quick": {"env": {"reward": []}}}}, r"key 'profiles\.quick\.env': axis 'reward' is empty"),
        (
            {"exclude": [{"env.rewrad": "dense"}]},
            r"exclude\[0\]: unknown key\(s\) env\.rewrad in \{'env\.rewrad': 'dense'\} \(selectable: ",
        ),
        (
            {"exclude": [{"label": "random", "seed": 7}]},
            r"exclude\[0\]: \{'label': 'random', 'seed': 7\} matches no run of the grid$",
        ),
        (
            {"algorithms": [{"name": "oracle", "label": "a"}, {"name": "oracle", "label": "b", "params": {"gain": 10.0}}]},
            r"algorithms\[1\] \(label 'b'\) defines the same run as the entry labelled 'a'",
        ),
    ],
)
def test_malformed_suites_fail_before_any_run(tmp_path, overrides, message):
    path = write_suite(tmp_path, **overrides)
    with pytest.raises(ReachbenchError, match=message):
        load_suite(path)


def test_an_exclude_may_address_runs_a_profile_leaves_out(tmp_path):
    path = write_suite(tmp_path, exclude=[{"label": "random", "seed": 1}, {"env.reward": "dense", "seed": 1}])
    assert len(load_suite(path).runs) == 5
    assert len(load_suite(path, "quick").runs) == 4  # quick: seed 0 only, nothing to exclude


def test_a_profile_exclude_drops_rows_for_that_profile_only(tmp_path):
    from reachbench.reports.report_spec import load_declarations

    figure = {
        "id": "f",
        "title": "t",
        "x": "steps",
        "y": "eval_success",
        "panels": [{"curves": [{"label": "r", "select": {"label": "random"}}]}],
    }
    profiles = {"confirm": {"seeds": [5], "exclude": [{"label": "random"}]}}
    path = write_suite(tmp_path, profiles=profiles, figures=[figure])
    assert {r.label for r in load_suite(path).runs} == {"oracle", "random"}
    confirm = load_suite(path, "confirm")
    assert {r.label for r in confirm.runs} == {"oracle"} and {r.config.seed for r in confirm.runs} == {5}
    assert {r.label for r in confirm.excluded} == {"random"} and len(confirm.excluded) == 2
    # A figure may still select the dropped rows: they are no typo, only not run here.
    assert load_declarations(confirm).figures[0].id == "f"
    with pytest.raises(ReachbenchError, match=r"profiles\.bad\.exclude\[0\]: \{'label': 'nope'\} matches no run of the grid"):
        load_suite(write_suite(tmp_path, name="b", profiles={"bad": {"exclude": [{"label": "nope"}]}}), "bad")


def test_unknown_profile_and_yaml_syntax_errors(tmp_path):
    with pytest.raises(ReachbenchError, match=r"profile 'huge' does not exist \(allowed: quick\)"):
        load_suite(write_suite(tmp_path), "huge")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: b\nalgorithms:\n  - name: oracle\n seeds: [0\n")
    with pytest.raises(ReachbenchError, match=r"broken\.yaml:4: YAML syntax error"):
        load_suite(broken)


def test_cli_rejects_bad_suite_without_running(tmp_path, capsys):
    path = write_suite(tmp_path, algorithms=[{"name": "nope"}])
    assert main(["run", str(path), "--results", str(tmp_path / "r")]) == 2
    assert "unknown algorithm 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_second_run_starts_nothing_and_says_so(tmp_path, capsys):
    path = write_suite(tmp_path)
    out = str(tmp_path / "r")
    assert main(["run", str(path), "--results", out, "--jobs", "2"]) == 0
    first = capsys.readouterr().out
    assert "8 to run" in first and "8 finished, 0 failed" in first
    assert len(list(Path(out).glob("*.mcap"))) == 8
    assert main(["run", str(path), "--results", out]) == 0
    second = capsys.readouterr().out
    assert "8 already done" in second and "0 to run" in second and "nothing to run" in second
    assert main(["status", str(path), "--results", out]) == 0
    assert "8 done, 0 missing, 0 failed" in capsys.readouterr().out


@pytest.mark.slow
def test_a_failing_run_is_isolated_and_retried_alone(tmp_path, capsys):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "oracle"}, {"name": "random", "params": {"fail_after_steps": 10}}],
        env={"horizon": 20},
        seeds=[0],
    )
    out = tmp_path / "r"
    assert main(["run", str(path), "--results", str(out), "--jobs", "2"]) == 1
    text = capsys.readouterr().out
    assert "1 finished, 1 failed" in text and "FAILED" in text and "fault injected" in text
    assert len(list(out.glob("*.mcap"))) == 1
    failure = next(out.glob("*.failed.json")).read_text()
    assert "Traceback" in failure and "RuntimeError: fault injected after 10 real steps" in failure
    assert not list(out.glob("*.partial"))
    # A plain rerun does not retry it; --retry-failed reruns only that one.
    assert main(["run", str(path), "--results", str(out)]) == 1
    assert "0 to run" in capsys.readouterr().out
    assert main(["run", str(path), "--results", str(out), "--retry-failed"]) == 1
    assert "1 to run" in capsys.readouterr().out


@pytest.mark.slow
def test_a_run_that_calls_sys_exit_fails_alone(tmp_path, capsys):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "oracle"}, {"name": "random", "params": {"fail_after_steps": 10, "fail_how": "exit"}}],
        env={"horizon": 20},
        seeds=[0],
    )
    out = tmp_path / "r"
    assert main(["run", str(path), "--results", str(out), "--jobs", "2"]) == 1
    assert "1 finished, 1 failed" in capsys.readouterr().out
    assert "SystemExit: fault injected after 10 real steps" in next(out.glob("*.failed.json")).read_text()


@pytest.mark.slow
def test_a_run_that_kills_its_worker_fails_alone_and_the_runs_beside_it_finish(tmp_path, capsys):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "oracle"}, {"name": "random", "params": {"fail_after_steps": 10, "fail_how": "kill"}}],
        env={"horizon": 20},
        seeds=[0],
        budget={"steps": 3000},
    )
    out = tmp_path / "r"
    # Both runs are in flight together when the random run kills its worker.
    assert main(["run", str(path), "--results", str(out), "--jobs", "2"]) == 1
    text = capsys.readouterr().out
    assert "1 finished, 1 failed" in text
    assert "FAILED" in text and "random" in text and "worker process died (killed by SIGKILL)" in text
    finished = [read_run(p) for p in out.glob("*.mcap")]
    assert [run.config["algorithm"] for run in finished] == ["oracle"]
    assert finished[0].summary["real_steps"] == 3000
    assert len(list(out.glob("*.failed.json"))) == 1
    assert not list(out.glob("*.partial"))


@pytest.mark.slow
def test_a_damaged_log_is_set_aside_and_its_run_redone(tmp_path, capsys):
    path = write_suite(tmp_path, algorithms=[{"name": "oracle"}], env={"horizon": 20}, seeds=[0, 1])
    out = tmp_path / "r"
    assert main(["run", str(path), "--results", str(out)]) == 0
    logs = sorted(out.glob("*.mcap"))
    intact = logs[1].read_bytes()
    damaged = logs[0].read_bytes()[:-100]  # as a crash of the machine mid-copy would leave it
    logs[0].write_bytes(damaged)
    with pytest.raises(ReachbenchError, match="not a readable run log"):
        read_run(logs[0])
    capsys.readouterr()
    assert main(["status", str(path), "--results", str(out)]) == 0
    assert "1 done, 0 missing, 0 failed, 1 corrupt" in capsys.readouterr().out
    assert main(["run", str(path), "--results", str(out)]) == 0
    text = capsys.readouterr().out
    assert "is not a whole MCAP file" in text and "1 finished, 0 failed" in text
    assert (out / f"{logs[0].stem}.mcap.corrupt").read_bytes() == damaged
    assert read_run(logs[0]).summary["real_steps"] == 40 and logs[1].read_bytes() == intact


def _digests(directory):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in directory.glob("*.mcap")}


@pytest.mark.slow
def test_sigkill_mid_run_keeps_finished_logs_and_resume_completes(tmp_path):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "random"}],
        env={"horizon": 50},
        seeds=[0, 1, 2],
        budget={"steps": 3000},
        evaluation={"every": 1000, "episodes": 2},
    )
    out = tmp_path / "r"
    command = [sys.executable, "-m", "reachbench.cli.main", "run", str(path), "--results", str(out), "--jobs", "1"]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    try:
        while time.time() < deadline and not (list(out.glob("*.mcap")) and list(out.glob("*.mcap.partial"))):
            time.sleep(0.05)
        before = _digests(out)
        assert before, "no run finished before the deadline"
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert len(before) < 3
    done_at_restart = len(_digests(out))  # a worker may have finished one more before it died
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert f"{done_at_restart} already done" in resumed.stdout
    after = _digests(out)
    assert len(after) == 3
    assert all(after[name] == digest for name, digest in before.items())
    assert not list(out.glob("*.partial"))


@pytest.mark.slow
def test_ctrl_c_stops_workers_cleanly_and_leaves_no_partial_log(tmp_path):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "random"}],
        env={"horizon": 50},
        seeds=[0, 1],
        budget={"steps": 20000},
        evaluation={"every": 5000, "episodes": 2},
    )
    out = tmp_path / "r"
    command = [sys.executable, "-m", "reachbench.cli.main", "run", str(path), "--results", str(out), "--jobs", "2"]
    # Ctrl-C in a terminal sends SIGINT to the whole foreground process group.
    proc = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 120
    # Both workers inside a run: a worker still starting up would print its own traceback.
    while time.time() < deadline and len(list(out.glob("*.mcap.partial"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "interrupted" in err and "Traceback" not in err
    assert list(out.glob("*.mcap*")) == []
    status = subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", "status", str(path), "--results", str(out)], capture_output=True, text=True
    )
    assert "0 done, 2 missing, 0 failed" in status.stdout


def test_profile_params_apply_to_the_algorithms_that_have_them(tmp_path):
    path = write_suite(
        tmp_path,
        algorithms=[{"name": "td3"}, {"name": "oracle"}],
        profiles={"quick": {"params": {"learning_starts": 50}}, "bad": {"params": {"learning_startz": 50}}},
    )
    quick = load_suite(path, "quick")
    assert {r.config.params.get("learning_starts") for r in quick.runs if r.config.algorithm == "td3"} == {50}
    assert all("learning_starts" not in r.config.params for r in quick.runs if r.config.algorithm == "oracle")
    with pytest.raises(ReachbenchError, match=r"profiles\.bad\.params: 'learning_startz' is a param of none"):
        load_suite(path, "bad")
