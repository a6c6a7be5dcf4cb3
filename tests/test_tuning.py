import glob
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import optuna
import pytest
import sqlalchemy.exc
import yaml
from optuna.trial import TrialState

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.reports.report_spec import load_declarations
from reachbench.tuning import optimize
from reachbench.tuning.optimize import default_storage, open_storage, open_study, tune
from reachbench.tuning.report import write_tune_report
from reachbench.tuning.study_spec import load_study

STUDY = {
    "name": "oracle-gain",
    "base": {"algorithm": "oracle", "env": {"horizon": 20}, "budget": {"steps": 40}, "evaluation": {"every": 20, "episodes": 3}},
    "search": {"gain": {"type": "float", "low": 0.01, "high": 20, "log": True}},
    "objective": "eval_success_auc",
    "seeds": [0, 1, 2],
    "sampler": {"type": "tpe", "seed": 0, "n_startup_trials": 2},
    "pruner": {"type": "median", "n_startup_trials": 1},
    # A good and a hopeless gain first, so that a prune between seeds is certain.
    "enqueue": [{"gain": 10.0}, {"gain": 0.01}],
}


def write_study(tmp_path, **overrides):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({**STUDY, **overrides}))
    return path


@pytest.mark.slow
def test_a_hopeless_trial_is_pruned_inside_its_first_seed_and_the_study_resumes(tmp_path, capsys):
    study = load_study(write_study(tmp_path))
    results = tmp_path / "results"
    storage = default_storage(study, results)
    first = tune(study, storage, results, total_trials=2, workers=1)
    assert [t.state for t in first.trials] == [TrialState.COMPLETE, TrialState.PRUNED]
    good, hopeless = first.trials
    assert sorted(good.user_attrs["seed_scores"]) == ["0", "1", "2"] and good.value == 1.0
    # Budget 40 steps, an evaluation every 20: three marks per seed, optuna steps 3i + k.
    assert optimize.marks_per_run(study.run_config({"gain": 10.0}, 0)) == 3
    assert good.intermediate_values == {step: 1.0 for step in range(9)}
    # The hopeless gain is pruned at the first mark after the warm-up (real step 20 of
    # seed 0, of 40): no seed finished, and its run left no log, finished or partial.
    assert hopeless.intermediate_values == {0: 0.0, 1: 0.0}
    assert "seed_scores" not in hopeless.user_attrs
    hopeless_run = study.run_config({"gain": 0.01}, 0).run_id
    assert not list(results.glob(f"{hopeless_run}*"))
    assert sorted(p.name for p in results.glob("*.mcap")) == sorted(f"{r}.mcap" for r in good.user_attrs["run_ids"].values())
    assert not list(results.glob("*.partial"))
    assert "2/2" in capsys.readouterr().err  # the progress bar over finished trials
    resumed = tune(study, storage, results, total_trials=4, workers=1)
    assert resumed._study_id == first._study_id
    assert [t.number for t in resumed.trials] == [0, 1, 2, 3]
    for trial in resumed.trials:
        if trial.state == TrialState.COMPLETE:
            assert len(trial.user_attrs["seed_scores"]) == 3


@pytest.mark.slow
def test_a_reused_seed_log_reports_its_marks_too(tmp_path):
    # The second study's trial runs nothing: its seeds' logs exist. The pruner still sees
    # every mark, read back from the logs.
    study = load_study(write_study(tmp_path, enqueue=[{"gain": 10.0}], pruner={"type": "none"}))
    results = tmp_path / "results"
    fresh = tune(study, default_storage(study, results), results, total_trials=1, workers=1).trials[0]
    logs = sorted(results.glob("*.mcap"))
    again = load_study(write_study(tmp_path, name="again", enqueue=[{"gain": 10.0}], pruner={"type": "none"}))
    reused = tune(again, default_storage(again, results), results, total_trials=1, workers=1).trials[0]
    assert sorted(results.glob("*.mcap")) == logs
    assert reused.intermediate_values == fresh.intermediate_values and len(fresh.intermediate_values) == 9


@pytest.mark.slow
def test_a_resumed_study_proposes_new_params(tmp_path):
    study = load_study(write_study(tmp_path, enqueue=[], sampler={"type": "random", "seed": 0}, pruner={"type": "none"}))
    results = tmp_path / "results"
    storage = default_storage(study, results)
    tune(study, storage, results, total_trials=2, workers=1)
    resumed = tune(study, storage, results, total_trials=4, workers=1)
    gains = [t.params["gain"] for t in resumed.trials]
    assert len(gains) == 4 and len(set(gains)) == 4, gains


@pytest.mark.slow
def test_an_interrupted_trial_is_failed_and_retried_on_restart(tmp_path):
    study = load_study(write_study(tmp_path, enqueue=[]))
    results = tmp_path / "results"
    storage = default_storage(study, results)
    optuna_study = open_study(study, storage)
    orphan = optuna_study.ask({"gain": optuna.distributions.FloatDistribution(0.01, 20, log=True)})
    orphan.set_user_attr("worker", f"{socket.gethostname()}:999999999")  # a pid that does not exist
    resumed = tune(study, storage, results, total_trials=2, workers=1)
    states = {t.number: t.state for t in resumed.trials}
    assert states[0] == TrialState.FAIL
    assert resumed.trials[1].params == resumed.trials[0].params  # enqueued again


@pytest.mark.slow
@pytest.mark.parametrize("choices, entries", [([2.0, 5.0], 2), ([10.0], 1)])
def test_tune_report_writes_plots_and_a_suite_that_loads(tmp_path, choices, entries):
    # choices [10.0]: the "tuned" gain is the default one, so the suite holds the base entry once.
    study = load_study(
        write_study(tmp_path, search={"gain": {"type": "categorical", "choices": choices}}, enqueue=[], pruner={"type": "none"})
    )
    results = tmp_path / "results"
    storage = default_storage(study, results)
    tuned = tune(study, storage, results, total_trials=2, workers=1)
    written = write_tune_report(study, tuned, tmp_path / "report")
    assert all(path.stat().st_size > 0 for path in written)
    assert {p.name for p in written} >= {"index.md", "best_suite.yaml", "history.png"}
    suite = load_suite(tmp_path / "report/best_suite.yaml")
    assert len(suite.file.algorithms) == entries and len(suite.runs) == entries * len(STUDY["seeds"])
    assert suite.file.algorithms[0].params["gain"] == tuned.best_params["gain"]
    # Fresh seeds: the best params were picked on 0, 1, 2, so those would flatter them.
    assert suite.file.seeds == [3, 4, 5]
    declarations = load_declarations(suite)
    if entries == 2:  # tuned vs base: a figure with both and a claim comparing them
        assert [c.label for c in declarations.figures[0].panels[0].curves] == ["tuned", "base"]
        check = declarations.claims[0].checks[0]
        assert check.metric.name == "eval_success_auc" and check.better == {"label": "oracle-tuned"}
    else:
        assert not declarations.figures and not declarations.claims
    assert "Best trial #" in (tmp_path / "report/index.md").read_text()


@pytest.mark.slow
def test_failed_trial_is_recorded_and_the_study_goes_on(tmp_path):
    path = write_study(
        tmp_path,
        base={**STUDY["base"], "algorithm": "random"},
        search={"fail_after_steps": {"type": "int", "low": 5, "high": 1000}},
        enqueue=[{"fail_after_steps": 5}],
        pruner={"type": "none"},
    )
    study = load_study(path)
    result = tune(study, default_storage(study, tmp_path / "r"), tmp_path / "r", total_trials=2, workers=1)
    assert result.trials[0].state == TrialState.FAIL
    assert len(result.trials) == 2


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            {"search": {"gane": {"type": "float", "low": 1, "high": 2}}},
            r"search\.gane: 'gane' is not a param of algorithm 'oracle' \(allowed: gain\)",
        ),
        (
            {"search": {"gain": {"type": "float", "low": 2, "high": 2}}},
            r"key 'search\.gain': empty range: low \(2\) must be below high \(2\)",
        ),
        (
            {"search": {"gain": {"type": "float", "low": 0, "high": 2, "log": True}}},
            r"key 'search\.gain': log scale needs a positive low bound",
        ),
        ({"search": {"gain": {"type": "categorical", "choices": []}}}, r"key 'search\.gain': categorical needs a non-empty list"),
        ({"objective": "luck"}, r"key 'objective\.name'"),
        (
            {"objective": {"name": "param_to_reach", "param": "gain", "of": "final_eval_success", "level": 0.9}},
            r"objective param_to_reach needs a sweep of runs",
        ),
        ({"base": {"algorithm": "sac", "budget": {"steps": 5}}}, r"base\.algorithm: unknown algorithm 'sac'"),
        ({"seeds": []}, r"key 'seeds'"),
        ({"enqueue": [{"gian": 1}]}, r"enqueue\[0\]: gian not in search"),
        ({"enqueue": [{"gain": -3}]}, r"study\.yaml: enqueue\[0\]: algorithm 'oracle' params: key 'gain'"),
        (
            {"search": {"gain": {"type": "categorical", "choices": [1.0, -2.0]}}},
            r"search\.gain: value -2\.0: algorithm 'oracle' params: key 'gain'",
        ),
        (
            {
                "base": {"algorithm": "td3", "budget": {"steps": 5}},
                "search": {"gamma": {"type": "float", "low": 0.9, "high": 1.5}},
                "enqueue": [],
            },
            r"search\.gamma: value 1\.5: algorithm 'td3' params: key 'gamma'",
        ),
        (
            {
                "base": {"algorithm": "random", "budget": {"steps": 5}},
                "search": {"fail_after_steps": {"type": "int", "low": 1, "high": 9, "step": 0.5}},
                "enqueue": [],
            },
            r"key 'search\.fail_after_steps': int needs whole numbers; step is 0\.5",
        ),
    ],
)
def test_bad_study_files_fail_before_any_trial(tmp_path, overrides, message):
    with pytest.raises(ReachbenchError, match=message):
        load_study(write_study(tmp_path, **overrides))


def _postgres_bin(name: str) -> str | None:
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return found[-1] if found else shutil.which(name)


@pytest.fixture
def postgres_url(tmp_path):
    """A real PostgreSQL server on loopback, in a temporary cluster (`.ci/run` installs
    the system's postgresql package)."""
    initdb, pg_ctl = _postgres_bin("initdb"), _postgres_bin("pg_ctl")
    if initdb is None or pg_ctl is None:
        pytest.fail("PostgreSQL is not installed (`apt-get install postgresql`; .ci/run does this)")
    # Outside pytest's tmp_path: that is private to root, and the server may not run as root.
    scratch = Path(tempfile.mkdtemp(prefix="reachbench-pg-"))
    os.chmod(scratch, 0o755)
    data = scratch / "data"
    data.mkdir()
    as_postgres = []
    if os.geteuid() == 0:
        shutil.chown(data, "postgres")
        as_postgres = ["runuser", "-u", "postgres", "--"]
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    subprocess.run([*as_postgres, initdb, "-D", str(data), "-A", "trust", "-U", "postgres"], check=True, capture_output=True)
    options = f"-h 127.0.0.1 -p {port} -k {data}"
    subprocess.run(
        [*as_postgres, pg_ctl, "-D", str(data), "-o", options, "-l", str(data / "log"), "-w", "start"],
        check=True,
        capture_output=True,
    )
    try:
        subprocess.run(
            [*as_postgres, _postgres_bin("createdb") or "createdb", "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "tune"],
            check=True,
            capture_output=True,
        )
        yield f"postgresql+psycopg2://postgres@127.0.0.1:{port}/tune"
    finally:
        subprocess.run([*as_postgres, pg_ctl, "-D", str(data), "-m", "fast", "-w", "stop"], capture_output=True)
        shutil.rmtree(scratch, ignore_errors=True)


class _DriverError(Exception):
    pass


def _lost_race(kind: type[sqlalchemy.exc.DBAPIError], message: str) -> Exception:
    return kind("CREATE TABLE studies (study_id SERIAL NOT NULL)", {}, _DriverError(message))


def _wrapped_in_optuna(error: Exception) -> Exception:
    try:
        raise optuna.exceptions.StorageInternalError("An exception is raised during the commit.") from error
    except optuna.exceptions.StorageInternalError as wrapped:
        return wrapped


@pytest.mark.parametrize(
    "race",
    [
        _lost_race(sqlalchemy.exc.ProgrammingError, 'relation "studies" already exists'),  # what CI once hit
        _lost_race(sqlalchemy.exc.IntegrityError, 'duplicate key value violates unique constraint "pg_type_typname_nsp_index"'),
        _wrapped_in_optuna(
            _lost_race(sqlalchemy.exc.IntegrityError, 'duplicate key value violates unique constraint "version_info_pkey"')
        ),
    ],
)
def test_a_worker_that_loses_the_table_creation_race_retries(monkeypatch, race):
    attempts = []

    def storage(url, **kwargs):
        attempts.append(url)
        if len(attempts) < 3:
            raise race
        return "opened"

    monkeypatch.setattr(optimize.optuna.storages, "RDBStorage", storage)
    monkeypatch.setattr(optimize.time, "sleep", lambda seconds: None)
    assert open_storage("postgresql://db/tune") == "opened"
    assert len(attempts) == 3


def test_a_storage_that_cannot_be_reached_fails_at_once_naming_the_url(monkeypatch):
    attempts = []

    def storage(url, **kwargs):
        attempts.append(url)
        raise sqlalchemy.exc.OperationalError("connect", {}, _DriverError("connection refused"))

    monkeypatch.setattr(optimize.optuna.storages, "RDBStorage", storage)
    with pytest.raises(
        ReachbenchError, match=r"--storage postgresql://db/tune: cannot open \(OperationalError.*connection refused"
    ):
        open_storage("postgresql://db/tune")
    assert len(attempts) == 1


@pytest.mark.slow
def test_two_tune_processes_share_one_postgres_study_without_duplicates(tmp_path, postgres_url):
    path = write_study(tmp_path, enqueue=[], pruner={"type": "none"})
    results = tmp_path / "results"
    command = [
        sys.executable,
        "-m",
        "reachbench.cli.main",
        "tune",
        str(path),
        "--trials",
        "6",
        "--storage",
        postgres_url,
        "--results",
        str(results),
    ]
    workers = [subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [w.communicate(timeout=300) for w in workers]
    assert all(w.returncode == 0 for w in workers), outputs
    study = optuna.load_study(study_name="oracle-gain", storage=postgres_url)
    trials = study.get_trials(deepcopy=False)
    numbers = [t.number for t in trials]
    assert len(numbers) == len(set(numbers)) and 6 <= len(trials) <= 7  # one extra if both start the last at once
    assert all(t.state == TrialState.COMPLETE and len(t.user_attrs["seed_scores"]) == 3 for t in trials)
    pids = {t.user_attrs["worker"] for t in trials}
    assert len(pids) == 2, "both processes ran trials of the one shared study"
    assert len({t._trial_id for t in trials}) == len(trials)


def test_shipped_study_files_load():
    shipped = sorted((Path(__file__).resolve().parent.parent / "suites/tune").glob("*.yaml"))
    assert shipped
    for path in shipped:
        study = load_study(path)
        assert study.file.search and len(study.file.seeds) >= 2


def test_a_stepped_range_is_checked_at_its_last_reachable_value(tmp_path):
    # 0.9 and 1.0 are reachable, 1.05 (beyond td3's gamma <= 1) is not.
    base = {"algorithm": "td3", "budget": {"steps": 5}}
    load_study(
        write_study(tmp_path, base=base, enqueue=[], search={"gamma": {"type": "float", "low": 0.9, "high": 1.05, "step": 0.1}})
    )
    with pytest.raises(ReachbenchError, match=r"search\.gamma: value 1\.1"):
        load_study(
            write_study(
                tmp_path, base=base, enqueue=[], search={"gamma": {"type": "float", "low": 0.9, "high": 1.15, "step": 0.1}}
            )
        )


@pytest.mark.slow
def test_a_database_study_retries_a_trial_whose_worker_stopped_beating(tmp_path, monkeypatch):
    """A RUNNING trial of a worker on another host that stopped sending heartbeats is failed
    after the grace period and tried again with the same params."""
    monkeypatch.setattr(optimize, "HEARTBEAT_SECONDS", 1)
    monkeypatch.setattr(optimize, "GRACE_SECONDS", 1)
    study = load_study(write_study(tmp_path, enqueue=[], pruner={"type": "none"}))
    url = f"sqlite:///{tmp_path / 'study.db'}"
    storage = open_storage(url)
    assert storage.get_heartbeat_interval() == 1
    assert isinstance(storage.get_heartbeat_stale_trial_callback(), optuna.storages.RetryHeartbeatStaleTrialCallback)
    with warnings.catch_warnings():  # asking outside optimize, as a dead worker's trial was
        warnings.simplefilter("ignore", UserWarning)
        orphan = open_study(study, url).ask({"gain": optuna.distributions.FloatDistribution(0.01, 20, log=True)})
    orphan.set_user_attr("worker", "another-host:4242")  # not this host's to judge by pid
    storage.record_heartbeat(orphan._trial_id)
    time.sleep(2.5)
    resumed = tune(study, url, tmp_path / "results", total_trials=2, workers=1)
    failed, retry = resumed.trials
    assert failed.state == TrialState.FAIL and retry.state == TrialState.COMPLETE
    assert retry.params == failed.params and retry.system_attrs["failed_trial"] == failed.number


def test_shared_tpe_uses_the_constant_liar(tmp_path):
    study = load_study(write_study(tmp_path))
    storage = default_storage(study, tmp_path / "results")
    assert open_study(study, storage, shared=True).sampler._constant_liar is True
    assert open_study(study, storage, shared=False).sampler._constant_liar is False
