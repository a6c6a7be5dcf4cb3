"""Plugins: the example package, a generated skeleton and broken plugins, each installed
for real (a wheel built into a target directory put on PYTHONPATH) and run in a suite."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from reachbench.runlog.reader import read_run

REPO = Path(__file__).resolve().parent.parent


def pip_install(package: Path, target: Path) -> None:
    # Build from a copy: an in-tree build would leave build/ and *.egg-info in the repo.
    copy = target.parent / f"src-{package.name}"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    package = copy
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--disable-pip-version-check",
            "--target",
            str(target),
            str(package),
        ],
        check=True,
        capture_output=True,
    )


def reachbench(args, site: Path, cwd: Path | None = None):
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd
    )


@pytest.mark.slow
def test_example_sac_her_plugin_runs_beside_td3_and_renders_its_figure(tmp_path):
    site = tmp_path / "site"
    pip_install(REPO / "examples/plugin-sac-her", site)
    listing = reachbench(["algorithms"], site)
    assert "sac-her: Soft Actor-Critic" in listing.stdout and "ent_coef" in listing.stdout
    suite = REPO / "examples/plugin-sac-her/suite.yaml"
    results, report = tmp_path / "results", tmp_path / "report"
    run = reachbench(["run", suite, "--profile", "tiny", "--results", results, "--jobs", "2"], site)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "4 finished, 0 failed" in run.stdout
    rendered = reachbench(["report", suite, "--profile", "tiny", "--results", results, "--out", report, "--no-pictures"], site)
    assert rendered.returncode == 0, rendered.stderr
    assert (report / "figures/plugin-sac-her.png").stat().st_size > 1000
    markdown = (report / "index.md").read_text()
    assert "SAC + HER (plugin)" in (report / "index.html").read_text()
    assert "**P1**" in markdown and "Runs: 4 of 4 done." in markdown
    sources = {
        run.config["algorithm"]: json.loads(run.meta["provenance"])["algorithm_source"]
        for run in map(read_run, results.glob("*.mcap"))
    }
    assert sources["sac-her"] == {
        "entry_point": "reachbench_sac_her:SACHER",
        "distribution": "reachbench-sac-her",
        "version": "0.1.0",
    }
    assert sources["td3"]["distribution"] == "reachbench"


@pytest.mark.slow
def test_generated_skeleton_passes_its_test_and_runs_in_a_suite(tmp_path):
    made = reachbench(["new-algorithm", "my-algo", "--dir", tmp_path], tmp_path)
    assert made.returncode == 0, made.stderr
    package = tmp_path / "reachbench-my-algo"
    site = tmp_path / "site"
    pip_install(package, site)
    own_test = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(package / "tests")],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(site)},
        cwd=tmp_path,
    )
    assert own_test.returncode == 0, own_test.stdout + own_test.stderr
    assert "2 passed" in own_test.stdout
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        yaml.safe_dump(
            {
                "name": "skeleton",
                "algorithms": [{"name": "my-algo"}, {"name": "oracle"}],
                "env": {"horizon": 20},
                "seeds": [0],
                "budget": {"steps": 40},
                "evaluation": {"every": 0, "episodes": 2},
            }
        )
    )
    run = reachbench(["run", suite, "--results", tmp_path / "results", "--jobs", "1"], site)
    assert run.returncode == 0 and "2 finished, 0 failed" in run.stdout, run.stdout + run.stderr
    again = reachbench(["new-algorithm", "my-algo", "--dir", tmp_path], tmp_path)
    assert again.returncode == 2 and "already exists" in again.stderr


BROKEN = {
    "raises-at-import": ("broken_import", "raise RuntimeError('boom at import')\n", "Thing"),
    "no-config": (
        "broken_config",
        textwrap.dedent("""
        import numpy as np
        from reachbench.core.algorithm import Algorithm
        class Thing(Algorithm):
            def train(self, total_steps): pass
            def predict(self, observation): return np.zeros((len(observation["observation"]), 4))
    """),
        "Thing",
    ),
    "bad-shape": (
        "broken_shape",
        textwrap.dedent("""
        import numpy as np
        from reachbench.core.algorithm import Algorithm, AlgorithmConfig
        class ThingConfig(AlgorithmConfig):
            pass
        class Thing(Algorithm):
            Config = ThingConfig
            def train(self, total_steps):
                self.env.reset()
            def predict(self, observation): return np.zeros((len(observation["observation"]), 2))
    """),
        "Thing",
    ),
}


@pytest.fixture
def broken_site(tmp_path):
    """A distribution with three broken plugins, laid out as an installed package would be."""
    site = tmp_path / "site"
    dist = site / "broken_plugins-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugins\nVersion: 0.1\n")
    lines = ["[reachbench.algorithms]"]
    for name, (module, source, cls) in BROKEN.items():
        (site / f"{module}.py").write_text(source)
        lines.append(f"{name} = {module}:{cls}")
    (dist / "entry_points.txt").write_text("\n".join(lines) + "\n")
    return site


@pytest.mark.slow
def test_broken_plugins_are_named_and_do_not_hide_the_others(broken_site):
    listing = reachbench(["algorithms"], broken_site)
    assert listing.returncode == 0
    out = listing.stdout
    assert "raises-at-import: BROKEN: plugin 'raises-at-import' failed to import: RuntimeError: boom at import" in out
    assert "no-config: BROKEN: plugin 'no-config': lacks a config" in out
    assert "bad-shape: " in out and "bad-shape: BROKEN" not in out  # shape errors show only when it acts
    assert "td3: Twin Delayed DDPG" in out and "oracle: " in out


@pytest.mark.slow
def test_broken_plugins_fail_only_their_own_runs_in_a_suite(tmp_path, broken_site):
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        yaml.safe_dump(
            {
                "name": "mixed",
                "algorithms": [{"name": n} for n in BROKEN] + [{"name": "oracle"}],
                "env": {"horizon": 20},
                "seeds": [0],
                "budget": {"steps": 40},
                "evaluation": {"every": 0, "episodes": 2},
                # A param no loadable algorithm has may be a broken plugin's: it must not stop the suite.
                "profiles": {"tiny": {"params": {"only_the_broken_know": 1}}},
            }
        )
    )
    dry = reachbench(["run", suite, "--profile", "tiny", "--dry-run", "--results", tmp_path / "dry"], broken_site)
    assert dry.returncode == 0 and "4 missing" in dry.stdout, dry.stderr
    results = tmp_path / "results"
    run = reachbench(["run", suite, "--results", results, "--jobs", "2"], broken_site)
    assert run.returncode == 1
    assert "1 finished, 3 failed" in run.stdout
    assert "failed to import: RuntimeError: boom at import" in run.stdout
    assert "lacks a config" in run.stdout
    assert "predict returned actions of shape (2, 2); expected (2, 4)" in run.stdout
    assert len(list(results.glob("*.mcap"))) == 1 and len(list(results.glob("*.failed.json"))) == 3
    status = reachbench(["status", suite, "--results", results], broken_site)
    assert "1 done, 0 missing, 3 failed" in status.stdout


@pytest.mark.slow
def test_a_name_registered_by_two_distributions_is_an_error_naming_both(tmp_path):
    site = tmp_path / "site"
    for dist in ("first", "second"):
        info = site / f"{dist}_plugin-0.1.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}-plugin\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(f"[reachbench.algorithms]\ntwice = {dist}_plugin:Algo\n")
    listing = reachbench(["algorithms"], site)
    assert (
        "twice: BROKEN: plugin 'twice': registered twice, by first-plugin (first_plugin:Algo) "
        "and second-plugin (second_plugin:Algo)"
    ) in listing.stdout or ("by second-plugin (second_plugin:Algo) and first-plugin (first_plugin:Algo)") in listing.stdout, (
        listing.stdout
    )
    run = reachbench(["run", "--algo", "twice", "--steps", "10", "--results", tmp_path / "r"], site)
    assert run.returncode == 2 and "registered twice" in run.stderr


@pytest.mark.slow
def test_new_algorithm_refuses_a_registered_name(tmp_path):
    made = reachbench(["new-algorithm", "td3", "--dir", tmp_path], tmp_path)
    assert made.returncode == 2 and "an algorithm named 'td3' is already registered" in made.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_the_examples_extending_suite_runs_only_the_sac_her_rows_beside_fig8s_logs(tmp_path):
    from reachbench.core.suite import load_suite
    from reachbench.testing.synthetic_logs import evaluation, write_suite_logs

    site = tmp_path / "site"
    pip_install(REPO / "examples/plugin-sac-her", site)
    results = tmp_path / "reference"
    fig8 = load_suite(REPO / "suites/paper/fig8.yaml", "paper")
    assert write_suite_logs(fig8, results, lambda run: ([], [evaluation(0, 0, 0.0), evaluation(3000, 60, 1.0)])) == 30
    suite = REPO / "examples/plugin-sac-her/fig8-sac-her.yaml"
    status = reachbench(["status", suite, "--profile", "paper", "--results", results], site)
    assert status.returncode == 0, status.stderr
    lines = status.stdout.splitlines()
    assert lines[0] == f"fig8-sac-her ({suite}, profile paper): 35 runs"
    missing = [line.split() for line in lines if line.startswith("  missing")]
    assert [(m[2], m[4]) for m in missing] == [("sac-her", f"seed={seed}") for seed in range(5)]
    assert "  30 done, 5 missing, 0 failed" in lines
    # The sac-her runs are fig8's protocol: its budget, evaluation and seeds.
    dry = reachbench(["run", suite, "--profile", "paper", "--results", results, "--dry-run"], site)
    planned = [line for line in dry.stdout.splitlines() if line.startswith("  missing")]
    assert dry.returncode == 0 and len(planned) == 5
    assert all(" sac-her " in line and line.rstrip().endswith("3000 steps") for line in planned)
