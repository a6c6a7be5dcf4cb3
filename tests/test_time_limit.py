import pytest
import yaml

from reachbench.cli.main import TIME_LIMIT_EXIT, main
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.execution.estimate import CostModel, write_probe
from reachbench.execution.time_limit import TimeLimit, parse_duration
from reachbench.store.results_dir import ResultStore


@pytest.mark.parametrize(
    ("text", "seconds"), [("5400", 5400), ("2h30m", 9000), ("90m", 5400), ("1.5h", 5400), ("45s", 45), ("1h2m3s", 3723)]
)
def test_durations_in_seconds_or_hms_parts(text, seconds):
    assert parse_duration(text) == seconds


@pytest.mark.parametrize("text", ["", "0", "-5", "2x", "30m2h", "1h1h", "h", "2h 30m", "1e3"])
def test_a_bad_duration_names_the_flag_and_what_is_allowed(text):
    with pytest.raises(ReachbenchError, match=r"--time-limit: .* is not a positive duration \(allowed: seconds"):
        parse_duration(text)


def test_a_run_is_admitted_while_its_estimate_fits_in_the_time_left():
    now = [0.0]
    costs = {"short": 10.0, "long": 100.0, "unpriced": None}
    limit = TimeLimit(60.0, costs.__getitem__, clock=lambda: now[0])
    assert limit.admits("short") and not limit.admits("long")
    now[0] = 45.0
    assert limit.admits("short") and limit.seconds_left() == 15.0
    now[0] = 55.0
    assert not limit.admits("short")
    assert limit.admits("unpriced") and limit.admits("unpriced") and list(limit.unpriced) == ["unpriced"]
    now[0] = 60.0
    assert not limit.admits("unpriced") and not limit.admits("short")


def test_a_run_without_an_estimate_is_admitted_on_its_guess_while_the_guess_fits():
    now = [0.0]
    guesses = {"cheap": 30.0, "dear": 500.0, "unknown": None}
    limit = TimeLimit(60.0, lambda run_id: None, guesses.__getitem__, clock=lambda: now[0])
    assert limit.admits("cheap") and not limit.admits("dear") and limit.admits("unknown")
    assert list(limit.guessed) == ["cheap"] and list(limit.unpriced) == ["unknown"]
    now[0] = 40.0
    assert not limit.admits("cheap") and limit.admits("unknown")


def test_the_guess_is_the_runs_steps_at_the_slowest_rate_known(tmp_path):
    runs = load_suite(_suite(tmp_path, steps=40)).runs
    random_run = next(r for r in runs if r.config.algorithm == "random")
    oracle_run = next(r for r in runs if r.config.algorithm == "oracle")
    assert CostModel.from_results(tmp_path / "r").slowest_rate_seconds(oracle_run.config) is None
    write_probe(tmp_path / "r", random_run.config, {"real_steps": 40, "wall_seconds": 400.0})
    model = CostModel.from_results(tmp_path / "r")
    assert model.run_seconds(oracle_run.config) is None
    assert model.slowest_rate_seconds(oracle_run.config) == pytest.approx(400.0)


def _suite(tmp_path, steps: int):
    path = tmp_path / "limit.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "limit",
                "algorithms": [{"name": "random"}, {"name": "oracle"}],
                "env": {"horizon": 20},
                "seeds": [0, 1],
                "budget": {"steps": steps},
                "evaluation": {"every": 0, "episodes": 1},
            }
        )
    )
    return path


@pytest.mark.slow
def test_runs_that_would_end_after_the_limit_stay_missing_for_the_next_call(tmp_path, capsys):
    path = _suite(tmp_path, steps=40)
    results = tmp_path / "r"
    runs = load_suite(path).runs
    random_runs = [r for r in runs if r.config.algorithm == "random"]
    oracle_runs = [r for r in runs if r.config.algorithm == "oracle"]
    # The random family costs 10 s a step (400 s a run), oracle 1 ms a step: under a 2-minute
    # limit both random runs, first in the queue, are passed over for the oracle runs.
    write_probe(results, random_runs[0].config, {"real_steps": 40, "wall_seconds": 400.0})
    write_probe(results, oracle_runs[0].config, {"real_steps": 40, "wall_seconds": 0.04})
    argv = ["run", str(path), "--results", str(results), "--jobs", "1"]
    assert main([*argv, "--time-limit", "2m"]) == TIME_LIMIT_EXIT
    out = capsys.readouterr().out
    store = ResultStore(results)
    assert [store.status(r.run_id) for r in oracle_runs] == ["done", "done"]
    assert [store.status(r.run_id) for r in random_runs] == ["missing", "missing"]
    assert "2 finished, 0 failed" in out
    assert "2 run(s) not started: the cost model expects them to end after the time limit (0:02:00)" in out
    assert "runs=2/2 done=2 failed=0 later=2" in out
    assert "80/80 [" in out  # the bar's total lost the runs held back
    # Without a limit the next call runs only what was held back.
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "2 already done" in out and "2 finished, 0 failed" in out
    assert [store.status(r.run_id) for r in random_runs] == ["done", "done"]


def test_the_limit_is_refused_where_it_cannot_act(tmp_path, capsys):
    path = str(_suite(tmp_path, steps=20))
    assert main(["run", path, "--dry-run", "--time-limit", "1h", "--results", str(tmp_path)]) == 2
    assert main(["run", path, "--executor", "ray", "--time-limit", "1h", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--time-limit goes with a run, not with --dry-run" in err
    assert "--time-limit is for the local executor" in err


@pytest.mark.slow
def test_runs_without_an_estimate_start_and_are_counted(tmp_path, capsys):
    path = _suite(tmp_path, steps=20)  # no log, no probe: nothing prices either family at first
    assert main(["run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1", "--time-limit", "1h"]) == 0
    out = capsys.readouterr().out
    assert "4 finished, 0 failed" in out
    # One worker: the first run starts unpriced and its log prices its second seed; the other
    # algorithm's first run is then guessed at that rate, and its log prices its second seed.
    assert "1 run(s) started without an estimate (no finished log or probe prices their run family)" in out
    assert "1 run(s) of an algorithm no log or probe prices were started on a guess (the slowest rate known)" in out


@pytest.mark.slow
def test_a_run_whose_guess_does_not_fit_stays_missing(tmp_path, capsys):
    path = _suite(tmp_path, steps=40)
    results = tmp_path / "r"
    runs = load_suite(path).runs
    random_runs = [r for r in runs if r.config.algorithm == "random"]
    # Only the random family is priced, at 10 s a step: 400 s a run. The unpriced oracle runs
    # are guessed at that rate too, so under a 5-minute limit nothing starts.
    write_probe(results, random_runs[0].config, {"real_steps": 40, "wall_seconds": 400.0})
    argv = ["run", str(path), "--results", str(results), "--jobs", "1"]
    assert main([*argv, "--time-limit", "5m"]) == TIME_LIMIT_EXIT
    out = capsys.readouterr().out
    store = ResultStore(results)
    assert [store.status(r.run_id) for r in runs] == ["missing"] * 4
    assert "4 run(s) not started" in out and "started without an estimate" not in out
    # With time for one run at the probe's rate, the first random run starts; its log
    # re-prices random at its real (fast) rate, so the guess for oracle, re-read at the next
    # start, falls with it: the first oracle run starts on a guess and its log prices the second.
    assert main([*argv, "--time-limit", "7m"]) == 0
    out = capsys.readouterr().out
    assert [store.status(r.run_id) for r in runs] == ["done"] * 4
    assert "1 run(s) of an algorithm no log or probe prices were started on a guess" in out


@pytest.mark.slow
def test_runs_held_back_make_the_exit_75_even_when_a_run_failed(tmp_path, capsys):
    path = tmp_path / "mixed.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "mixed",
                "env": {"horizon": 20},
                "seeds": [0],
                "budget": {"steps": 40},
                "evaluation": {"every": 0, "episodes": 1},
                "algorithms": [{"name": "oracle"}, {"name": "random", "params": {"fail_after_steps": 5}}],
            }
        )
    )
    results = tmp_path / "r"
    oracle, failing = load_suite(path).runs
    write_probe(results, oracle.config, {"real_steps": 40, "wall_seconds": 4000.0})  # held back
    write_probe(results, failing.config, {"real_steps": 40, "wall_seconds": 0.04})
    argv = ["run", str(path), "--results", str(results), "--jobs", "1"]
    assert main([*argv, "--time-limit", "10m"]) == TIME_LIMIT_EXIT
    out = capsys.readouterr().out
    assert "0 finished, 1 failed" in out and "1 run(s) failed" in out and "1 run(s) not started" in out
    # The last call, with nothing held back, reports the failure.
    assert main(argv) == 1


def test_a_run_with_a_snapshot_is_priced_at_the_part_after_it(tmp_path, monkeypatch):
    from reachbench.execution.suite_runner import _FreshEstimates
    from reachbench.store.snapshot import code_version

    runs = load_suite(_suite(tmp_path, steps=40)).runs
    random_run = next(r for r in runs if r.config.algorithm == "random")
    oracle_run = next(r for r in runs if r.config.algorithm == "oracle")
    results = tmp_path / "r"
    write_probe(results, random_run.config, {"real_steps": 40, "wall_seconds": 400.0})
    store = ResultStore(results)
    code = code_version()
    headers = {random_run.run_id: {"budget_steps": 40, "budget_episodes": None, "real_steps": 30, "code_version": code}}
    monkeypatch.setattr(ResultStore, "snapshot", lambda self, run_id: headers.get(run_id))
    prices = _FreshEstimates(store, {r.run_id: r for r in (random_run, oracle_run)})
    assert prices(random_run.run_id) == pytest.approx(100.0)  # a quarter of 400 s is left
    assert prices(oracle_run.run_id) is None and prices.guess(oracle_run.run_id) == pytest.approx(400.0)
    headers[oracle_run.run_id] = {"budget_steps": 40, "real_steps": 20, "code_version": code}
    assert prices.guess(oracle_run.run_id) == pytest.approx(200.0)
    # Another code version's snapshot is refused at the start, and the run starts over.
    headers[oracle_run.run_id]["code_version"] = "0" * 40
    assert prices.guess(oracle_run.run_id) == pytest.approx(400.0)
    # Under a 2-minute limit the resumed run fits, where the whole run would not.
    assert TimeLimit(120.0, prices, prices.guess).admits(random_run.run_id)
    del headers[random_run.run_id]
    assert not TimeLimit(120.0, prices, prices.guess).admits(random_run.run_id)
