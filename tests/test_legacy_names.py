"""The old top-level packages `harness` and `algorithms` still import, for one release, as
the very modules they moved to, and say so."""

from __future__ import annotations

import subprocess
import sys

import pytest

from reachbench.legacy_names import MOVES, new_name


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_import_harness_works_and_warns_that_it_moved():
    done = _python("import harness")
    assert done.returncode == 0, done.stderr
    assert "FutureWarning: the package 'harness' is now part of 'reachbench'" in done.stderr


@pytest.mark.slow
def test_an_old_module_is_the_new_module_itself_so_old_pickles_still_load():
    done = _python(
        "import pickle, warnings\n"
        "warnings.simplefilter('ignore')\n"
        "import harness.run, reachbench.execution.single_run as new\n"
        "from algorithms.sb3_offpolicy import TD3\n"
        "from reachbench.algorithms.sb3_offpolicy import TD3 as NewTD3\n"
        "from reachbench.core.config import Budget\n"
        "assert harness.run is new and TD3 is NewTD3\n"
        "assert new.__spec__.name == 'reachbench.execution.single_run'  # the alias leaves it its own\n"
        "assert pickle.loads(b'charness.config\\nBudget\\n.') is Budget  # a class pickled by its old path\n"
        "print('ok')\n"
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_every_moved_name_is_a_module_of_the_new_package():
    import importlib.util

    for old in MOVES:
        assert importlib.util.find_spec(new_name(old)) is not None, old
    assert new_name("harness.reports.spec.ReportSpec") == "reachbench.reports.report_spec.ReportSpec"
    assert new_name("numpy.linalg") == "numpy.linalg"
