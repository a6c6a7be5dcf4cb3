"""The first estimate on a new machine: the reference's shipped rates, scaled by this
machine's calibration (injected here: no test times the machine), superseded family by
family by this machine's own logs."""

import csv
import json
import math
from pathlib import Path

import pytest

from reachbench.core.config import resolve_run_config
from reachbench.core.suite import load_suite
from reachbench.execution import machine_speed
from reachbench.execution.estimate import CostModel, estimate, family_key
from reachbench.execution.machine_speed import CALIBRATION_VERSION, Calibration
from reachbench.execution.reference_rates import (
    CalibratedReference,
    ReferenceRates,
    evaluation_env_steps,
    rates_from_results,
    scaled_rate,
    shipped,
)
from reachbench.execution.reference_rates import main as write_rates
from reachbench.testing.synthetic_logs import write_log

REPO = Path(__file__).resolve().parent.parent
REFERENCE = Calibration(td3_update_seconds=0.01, mujoco_step_seconds=0.001)


def oracle(every: int, episodes: int = 2, steps: int = 100, seed: int = 0):
    return resolve_run_config("oracle", {}, {"horizon": 25}, seed, {"steps": steps}, {"every": every, "episodes": episodes})


def test_evaluation_steps_count_the_start_every_mark_and_the_end():
    assert evaluation_env_steps(oracle(every=0)) == 2 * 2 * 25  # start and end only
    assert evaluation_env_steps(oracle(every=50)) == 3 * 2 * 25  # 0, 50, 100
    assert evaluation_env_steps(oracle(every=30)) == 5 * 2 * 25  # 0, 30, 60, 90 and the end at 100


def test_a_rate_scales_its_mujoco_share_and_its_torch_share_by_their_own_ratios():
    config = oracle(every=0)  # 100 real steps and 100 evaluation steps: 2 MuJoCo steps per real step
    # 0.002 s of each real step's 0.01 s are MuJoCo at the reference's 0.001 s a step; 0.008 s torch.
    machine = Calibration(td3_update_seconds=0.005, mujoco_step_seconds=0.002)
    assert scaled_rate(0.01, config, REFERENCE, machine) == pytest.approx(0.002 * 2 + 0.008 * 0.5)
    assert scaled_rate(0.01, config, REFERENCE, REFERENCE) == pytest.approx(0.01)
    # A rate below its MuJoCo share (a cheaper simulator path) is all MuJoCo.
    assert scaled_rate(0.0015, config, REFERENCE, machine) == pytest.approx(0.003)


def reference(rates: dict, machine: Calibration) -> CalibratedReference:
    return CalibratedReference(ReferenceRates(rates, {k: 1 for k in rates}, REFERENCE), lambda: machine)


def test_an_empty_results_dir_gets_a_finite_estimate_labelled_calibrated(tmp_path):
    machine = Calibration(td3_update_seconds=0.02, mujoco_step_seconds=0.001)  # torch twice as slow
    priced, by_algorithm = oracle(every=0), oracle(every=50)
    model = CostModel.from_results(tmp_path / "empty", reference({family_key(priced): 0.01, "oracle@mujoco": 0.004}, machine))
    # Family rate: 0.002 s MuJoCo + 0.008 s torch x 2; the other family takes oracle@mujoco's
    # 0.004 s, of which 0.0025 s are MuJoCo (2.5 steps a real step) and 0.0015 s torch x 2.
    expected = {priced.run_id: (0.002 + 0.016) * 100, by_algorithm.run_id: (0.0025 + 0.003) * 100}
    for config in (priced, by_algorithm):
        price = model.price(config)
        assert price is not None and price.calibrated and price.seconds == pytest.approx(expected[config.run_id])
    result = estimate([priced, by_algorithm], model, workers=1)
    assert math.isfinite(result.wall_seconds) and result.wall_seconds == pytest.approx(sum(expected.values()))
    factor = sum(expected.values()) / (0.01 * 100 + 0.004 * 100)
    text = result.describe()
    assert text.startswith("estimated wall time of 2 missing run(s) on 1 worker(s): 0 h 00 min (")
    assert (
        f"2 run(s) calibrated from the reference's rates x machine speed {factor:.2f} (this machine's time over the "
        "reference machine's: TD3 update 2.00, MuJoCo step 1.00), no finished log of their family here yet"
    ) in text
    assert "finished log(s)" not in text.split("(")[1].split(";")[0]  # no claim of local logs
    unknown = resolve_run_config("random", {}, {"horizon": 25}, 0, {"steps": 100}, {"every": 0, "episodes": 2})
    assert model.price(unknown) is None
    nothing = estimate([unknown], model, workers=1).describe()
    assert nothing.startswith(
        "no estimate yet for 1 missing run(s): no finished run of random on this machine, nor in the reference's rates"
    )


def test_this_machines_logs_supersede_the_reference_family_by_family(tmp_path):
    mine, theirs, other = oracle(every=0), oracle(every=50), oracle(every=20, episodes=1)
    results = tmp_path / "results"
    write_log(results, mine.model_copy(update={"seed": 5}), [], [], summary={"real_steps": 100, "wall_seconds": 3.0})
    calls = []

    def machine() -> Calibration:
        calls.append(1)
        return REFERENCE

    model = CostModel.from_results(
        results,
        CalibratedReference(
            ReferenceRates({family_key(mine): 0.01, family_key(theirs): 0.02, "oracle": 0.05}, {}, REFERENCE), machine
        ),
    )
    assert model.price(mine).seconds == pytest.approx(3.0) and not model.price(mine).calibrated
    assert not calls  # a run this machine's logs price needs no timing of the machine
    assert model.price(theirs).seconds == pytest.approx(2.0) and model.price(theirs).calibrated
    # A family neither has: this machine's log of the algorithm comes before the reference's.
    assert model.price(other).seconds == pytest.approx(3.0) and not model.price(other).calibrated
    text = estimate([mine, theirs], model, workers=2).describe()
    assert "(from 1 finished log(s) on this machine; 1 run(s) calibrated from the reference's rates x machine speed 1.00" in text
    assert len(calls) == 1  # timed once, then kept


def test_the_machine_calibration_is_cached_per_machine_and_read_back(tmp_path, monkeypatch):
    path = tmp_path / "speed.json"
    assert machine_speed.cached(path) is None
    machine_speed.remember(Calibration(0.02, 0.003), path)
    assert machine_speed.cached(path) == Calibration(0.02, 0.003)
    entries = json.loads(path.read_text())
    assert list(entries) == [machine_speed.machine_key()] and f"v{CALIBRATION_VERSION}" in machine_speed.machine_key()
    # Another machine's entry (another host, CPU or torch) is not this one's.
    path.write_text(json.dumps({"elsewhere": entries[machine_speed.machine_key()]}))
    assert machine_speed.cached(path) is None
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert machine_speed.cache_path() == tmp_path / "cache/reachbench/machine-speed.json"
    monkeypatch.setattr(machine_speed, "measure", lambda: Calibration(0.5, 0.5))
    assert machine_speed.this_machine() == Calibration(0.5, 0.5)  # measured, then kept
    monkeypatch.setattr(machine_speed, "measure", lambda: pytest.fail("measured again"))
    assert machine_speed.this_machine() == Calibration(0.5, 0.5)
    with pytest.raises(ValueError, match="calibration times must be positive"):
        Calibration(0.0, 0.001)


def test_the_shipped_rates_price_the_paper_suites_families():
    rates = shipped()
    assert rates is not None and rates.calibration.td3_update_seconds > 0 and rates.calibration.mujoco_step_seconds > 0
    suite = load_suite(REPO / "suites/paper/fig8.yaml", "paper")
    for label in ("mppi", "mbmf-mpc", "td3-her"):
        run = next(r for r in suite.runs if r.label == label)
        assert family_key(run.config) in rates.seconds_per_step, (
            f"fig8's {label} family: regenerate reachbench/data/reference_rates.json"
        )
    for algorithm in ("ddpg", "td3", "mf-td3", "mbmf-mpc", "mbmf-mppi", "oracle", "random", "planner-bench"):
        assert rates.seconds_per_step[algorithm] > 0
    # At the reference's own speed, a family's estimate is its median rate times its steps.
    run = next(r for r in suite.runs if r.label == "mppi")
    model = CostModel.from_results(Path("/nonexistent"), CalibratedReference(rates, lambda: rates.calibration))
    assert model.run_seconds(run.config) == pytest.approx(rates.seconds_per_step[family_key(run.config)] * 3000)


def test_the_rates_file_is_regenerated_from_a_results_dir_and_its_manifest(tmp_path, capsys):
    results = tmp_path / "results"
    for seed, seconds in enumerate((1.0, 2.0, 4.0)):
        write_log(results, oracle(every=0, seed=seed), [], [], summary={"real_steps": 100, "wall_seconds": seconds})
    manifest = tmp_path / "logs.csv"
    with open(manifest, "w", newline="") as stream:
        writer = csv.DictWriter(stream, ["run_id", "suites", "run", "status", "wall_seconds"])
        writer.writeheader()
        for seed, seconds in enumerate((1.0, 2.0, 4.0)):
            # The manifest leaves out seed 2 and gives seed 1 another wall time: it is what counts.
            if seed < 2:
                writer.writerow(
                    {
                        "run_id": oracle(every=0, seed=seed).run_id,
                        "suites": "s",
                        "run": "oracle",
                        "status": "done",
                        "wall_seconds": seconds * 3,
                    }
                )
    measured = rates_from_results(results)
    assert measured.seconds_per_step[family_key(oracle(every=0))] == pytest.approx(0.02) and measured.used == 3
    listed = rates_from_results(results, manifest)
    assert listed.seconds_per_step["oracle"] == pytest.approx(0.045) and listed.used == 2
    assert listed.rows[family_key(oracle(every=0))] == ["s: oracle"]
    out = tmp_path / "rates.json"
    out.write_text(
        json.dumps(
            {
                "calibration": {"td3_update_seconds": 0.01, "mujoco_step_seconds": 0.001, "version": CALIBRATION_VERSION},
                "rates": {},
            }
        )
    )
    assert write_rates([str(results), "--manifest", str(manifest), "--out", str(out), "--keep-calibration"]) == 0
    written = ReferenceRates.from_json(out.read_text(), str(out))
    assert written is not None and written.calibration == REFERENCE
    assert written.seconds_per_step["oracle@mujoco"] == pytest.approx(0.045) and written.logs["oracle"] == 2
    assert "2 finished logs" in capsys.readouterr().out
    assert write_rates([str(tmp_path / "none"), "--out", str(out), "--keep-calibration"]) == 2
    assert "no finished log with a summary" in capsys.readouterr().err
