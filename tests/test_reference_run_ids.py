"""The reference's run ids stay what its logs are named: the paper suites, expanded at the
paper profile, give exactly the runs of `reports/paper/data/logs.csv`.

A run id is a digest of the run's whole config, so renaming a module, moving a config field
or changing a default changes it and orphans the reference's logs. This test fails first.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from reachbench.core.suite import load_suite

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = ROOT / "reports" / "paper" / "data" / "logs.csv"


def _manifest() -> dict[str, set[str]]:
    """Suite name -> the run ids the report lists for it (a run shared by suites is in each)."""
    by_suite: dict[str, set[str]] = {}
    with MANIFEST.open(encoding="utf-8") as stream:
        for row in csv.DictReader(stream):
            for suite in row["suites"].split():
                by_suite.setdefault(suite, set()).add(row["run_id"])
    return by_suite


@pytest.mark.slow
def test_every_reference_run_id_comes_out_of_its_suite_file():
    manifest = _manifest()
    suite_files = {
        path.stem: path for path in [*sorted((ROOT / "suites" / "paper").glob("*.yaml")), ROOT / "suites" / "baselines.yaml"]
    }
    assert set(manifest) <= set(suite_files)
    for name, ids in sorted(manifest.items()):
        expanded = {run.run_id for run in load_suite(suite_files[name], "paper").runs}
        assert expanded == ids, f"{name}: {len(ids - expanded)} reference run(s) no longer expanded, {len(expanded - ids)} new"


def test_the_manifest_holds_the_reference_runs():
    with MANIFEST.open(encoding="utf-8") as stream:
        done = [row["run_id"] for row in csv.DictReader(stream) if row["status"] == "done"]
    assert len(done) >= 271 and len(set(done)) == len(done)
