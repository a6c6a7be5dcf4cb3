import pytest

from reachbench.cli.main import main
from reachbench.core.config import resolve_run_config
from reachbench.execution.estimate import CostModel, estimate, pack_onto_workers
from reachbench.execution.single_run import execute_run, peak_rss_mb
from reachbench.runlog.reader import read_run


def test_runs_are_packed_longest_first_onto_the_worker_that_frees_up_first():
    assert pack_onto_workers([3, 5, 3, 4, 3], 2) == 10  # 5+3 | 4+3+3
    assert pack_onto_workers([3, 5, 3, 4, 3], 1) == 18
    assert pack_onto_workers([7, 1, 1], 3) == 7
    assert pack_onto_workers([], 2) == 0
    with pytest.raises(ValueError, match="workers must be positive"):
        pack_onto_workers([1.0], 0)


def _oracle(steps: int, seed: int):
    return resolve_run_config("oracle", {}, {"horizon": 25}, seed, {"steps": steps}, {"every": 0, "episodes": 2})


@pytest.mark.slow
def test_the_cost_model_is_calibrated_on_finished_logs(results_dir):
    before = peak_rss_mb()
    logs = [read_run(execute_run(_oracle(100, seed), results_dir)) for seed in (0, 1, 2)]
    rates = sorted(log.summary["wall_seconds"] / log.summary["real_steps"] for log in logs)
    for log in logs:
        assert log.summary["real_steps_per_second"] == pytest.approx(100 / log.summary["wall_seconds"], rel=1e-2)
        # The process's peak memory so far: at least what torch and MuJoCo take, and never below
        # what it was before (in a full test session, earlier tests set the peak).
        assert 100 < log.summary["peak_rss_mb"] and log.summary["peak_rss_mb"] >= before
    model = CostModel.from_results(results_dir)
    family = next(key for key in model.logs if key.startswith("family:"))
    assert model.logs == {family: 3, "oracle": 3, "oracle@mujoco": 3} and model.calibration_logs == 3
    assert model.seconds_per_step["oracle"] == pytest.approx(rates[1], rel=1e-3)  # the median
    # A missing run costs its budget at that rate; one of an algorithm without logs is named, not guessed.
    big = _oracle(2000, 7)
    assert model.run_seconds(big) == pytest.approx(2000 * rates[1], rel=1e-3)
    unknown = resolve_run_config("random", {}, {"horizon": 25}, 0, {"steps": 100}, {"every": 0, "episodes": 2})
    assert model.run_seconds(unknown) is None
    result = estimate([big, big.model_copy(update={"seed": 8}), unknown], model, workers=2)
    assert result.wall_seconds == pytest.approx(2000 * rates[1], rel=1e-3)
    assert result.without_data == ("random",) and result.runs == 3
    assert "3 missing run(s) on 2 worker(s)" in result.describe() and "no finished run yet of random" in result.describe()


def _suite_file(tmp_path, algorithms: str, seeds: str, steps: int, every: int):
    suite = tmp_path / "s.yaml"
    suite.write_text(
        f"name: s\nalgorithms: {algorithms}\nenv: {{horizon: 25}}\nseeds: {seeds}\n"
        f"budget: {{steps: {steps}}}\nevaluation: {{every: {every}, episodes: 2}}\n"
    )
    return suite, tmp_path / "r"


@pytest.mark.slow
def test_dry_run_and_status_print_the_estimate(tmp_path, capsys):
    suite, results = _suite_file(tmp_path, "[{name: oracle}]", "[0, 1]", 50, 0)
    # No finished log here: the reference's rates price them (at machine speed 1: tests/conftest.py).
    assert main(["run", str(suite), "--dry-run", "--results", str(results), "--jobs", "2"]) == 0
    first = capsys.readouterr().out
    assert "estimated wall time of 2 missing run(s) on 2 worker(s): 0 h 00 min" in first
    assert "(2 run(s) calibrated from the reference's rates x machine speed 1.00" in first
    assert "from 0 finished log(s)" not in first
    assert main(["run", str(suite), "--results", str(results), "--jobs", "1"]) == 0
    assert "2 run(s) calibrated from the reference's rates" in capsys.readouterr().out
    assert main(["status", str(suite), "--results", str(results)]) == 0
    assert "nothing to run" in capsys.readouterr().out
    # Seeds 2-4 of the same runs: priced by the two finished logs.
    suite.write_text(suite.read_text().replace("seeds: [0, 1]", "seeds: [0, 1, 2, 3, 4]"))
    assert main(["run", str(suite), "--dry-run", "--results", str(results), "--jobs", "1"]) == 0
    priced = capsys.readouterr().out
    assert "estimated wall time of 3 missing run(s) on 1 worker(s)" in priced
    assert "(from 2 finished log(s) on this machine)" in priced and "calibrated" not in priced


@pytest.mark.slow
def test_a_runs_own_family_calibrates_it_before_its_algorithm(results_dir):
    # Two families of one algorithm at different costs: 25-step episodes with an evaluation
    # of 2 episodes every 20 steps cost more per real step than no evaluation at all.
    cheap = [resolve_run_config("oracle", {}, {"horizon": 25}, s, {"steps": 200}, {"every": 0, "episodes": 1}) for s in (0, 1, 2)]
    dear = [resolve_run_config("oracle", {}, {"horizon": 25}, s, {"steps": 200}, {"every": 20, "episodes": 4}) for s in (0, 1, 2)]
    rates = {}
    for name, configs in (("cheap", cheap), ("dear", dear)):
        logs = [read_run(execute_run(config, results_dir)) for config in configs]
        rates[name] = sorted(log.summary["wall_seconds"] / log.summary["real_steps"] for log in logs)[1]
    assert rates["dear"] > 1.5 * rates["cheap"]
    model = CostModel.from_results(results_dir)
    # Another seed and budget of each family: its own family's median, not the algorithm's.
    assert model.run_seconds(cheap[0].model_copy(update={"seed": 9})) == pytest.approx(200 * rates["cheap"], rel=1e-3)
    longer = dear[0].model_copy(update={"seed": 9, "budget": dear[0].budget.model_copy(update={"steps": 1000})})
    assert model.run_seconds(longer) == pytest.approx(1000 * rates["dear"], rel=1e-3)
    # A family never run falls back to the algorithm's median over both families.
    other = resolve_run_config("oracle", {}, {"horizon": 25}, 0, {"steps": 100}, {"every": 50, "episodes": 1})
    assert model.run_seconds(other) == pytest.approx(100 * model.seconds_per_step["oracle"], rel=1e-3)


@pytest.mark.slow
def test_a_probe_prices_a_family_until_a_finished_log_of_it_exists(tmp_path, capsys):
    suite, results = _suite_file(tmp_path, "[{name: oracle}, {name: random}]", "[0, 1, 2]", 3000, 1000)
    assert main(["run", str(suite), "--probe", "--results", str(results)]) == 2  # --probe needs --dry-run
    assert main(["run", str(suite), "--dry-run", "--probe", "--results", str(results), "--jobs", "2"]) == 0
    out = capsys.readouterr().out
    # Two families (oracle, random), one probe each of the probe length, none of the 6 runs done.
    assert "probing 2 run families" in out and "at most 2000 real steps" in out
    assert "estimated wall time of 6 missing run(s) on 2 worker(s)" in out and "from 0 finished log(s) and 2 probe(s)" in out
    probes = sorted((results / ".probes").glob("*.json"))
    assert len(probes) == 2 and not list(results.glob("*.mcap"))
    model = CostModel.from_results(results)
    config = resolve_run_config("oracle", {}, {"horizon": 25}, 1, {"steps": 3000}, {"every": 1000, "episodes": 2})
    probed = model.run_seconds(config)
    assert probed is not None and probed > 0
    # A second --probe finds nothing left to price.
    assert main(["run", str(suite), "--dry-run", "--probe", "--results", str(results)]) == 0
    assert "every run family is priced already" in capsys.readouterr().out
    # A finished log of the family replaces its probe.
    log = read_run(execute_run(config.model_copy(update={"seed": 7}), results))
    model = CostModel.from_results(results)
    assert model.run_seconds(config) == pytest.approx(3000 * log.summary["wall_seconds"] / log.summary["real_steps"], rel=1e-3)
    assert model.probes == 1 and model.calibration_logs == 1


def test_a_log_records_the_rate_of_its_second_half(results_dir):
    log = read_run(execute_run(_oracle(101, 0), results_dir))
    assert log.summary["second_half_steps"] == 51
    assert 0 < log.summary["second_half_seconds"] < log.summary["wall_seconds"]


@pytest.mark.slow
def test_a_run_no_longer_than_a_probe_is_kept_as_its_own_finished_log(tmp_path, capsys):
    suite, results = _suite_file(tmp_path, "[{name: oracle}]", "[0, 1]", 60, 0)
    assert main(["run", str(suite), "--dry-run", "--probe", "--results", str(results), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "the whole run, kept as its log" in out and "from 1 finished log(s) on this machine" in out
    assert len(list(results.glob("*.mcap"))) == 1 and not (results / ".probes").exists()
    assert main(["status", str(suite), "--results", str(results)]) == 0
    assert "1 done, 1 missing" in capsys.readouterr().out


@pytest.mark.slow
def test_status_counts_a_run_in_flight_at_the_part_it_has_left(tmp_path, capsys):
    import os
    import socket

    from reachbench.core.suite import load_suite
    from reachbench.store.results_dir import InFlight

    suite, results = _suite_file(tmp_path, "[{name: oracle}]", "[0, 1]", 400, 0)
    assert main(["run", str(suite), "--results", str(results), "--jobs", "1", "--quiet"]) == 0
    model = CostModel.from_results(results)
    suite.write_text(suite.read_text().replace("seeds: [0, 1]", "seeds: [0, 1, 2, 3]"))
    flying, waiting = (run for run in load_suite(suite).runs if run.config.seed >= 2)
    whole = model.run_seconds(flying.config)
    assert whole is not None and whole > 0
    part = estimate([flying.config, waiting.config], model, workers=1, done={flying.run_id: 0.75})
    assert part.wall_seconds == pytest.approx(1.25 * whole) and part.running == 1
    assert "2 missing run(s) (1 running, counted at what is left) on 1 worker(s)" in part.describe()
    assert estimate([flying.config], model, 1, {flying.run_id: 3.0}).wall_seconds == 0.0  # capped at done
    # The fraction comes from what the budget counts; a file that says nothing gives none.
    assert InFlight(1, "h", True, {"budget_steps": 400, "real_steps": 100}).fraction_done() == 0.25
    assert InFlight(1, "h", True, {"budget_episodes": 8, "episodes": 6, "real_steps": 1}).fraction_done() == 0.75
    assert InFlight(1, "h", True, {"budget_steps": None, "real_steps": 5}).fraction_done() is None
    assert InFlight(1, "h", True, None).fraction_done() is None

    owner = f"{os.getpid()}@{socket.gethostname()}"
    (results / f"{flying.run_id}.{owner}.mcap.partial").write_bytes(b"")
    (results / f"{flying.run_id}.{owner}.progress.json").write_text(
        '{"budget_steps": 400, "budget_episodes": null, "episodes": 12, "real_steps": 300, "last_evaluation": null}'
    )

    assert main(["status", str(suite), "--results", str(results)]) == 0
    status = capsys.readouterr().out
    assert "2 missing run(s) (1 running, counted at what is left)" in status
    # A `run` beside it leaves the run in flight to its process: the dry run counts only the other.
    assert main(["run", str(suite), "--dry-run", "--results", str(results), "--jobs", str(os.cpu_count() or 1)]) == 0
    dry = capsys.readouterr().out
    assert "of 1 missing run(s) on" in dry and "counted at what is left" not in dry
    # Another host's process cannot be checked from here: a `run` here would compute its run whole.
    for path in results.glob(f"{flying.run_id}.{owner}.*"):
        path.rename(results / path.name.replace(f"@{socket.gethostname()}", "@another-host"))
    assert main(["run", str(suite), "--dry-run", "--results", str(results), "--jobs", str(os.cpu_count() or 1)]) == 0
    assert "of 2 missing run(s) on" in capsys.readouterr().out
