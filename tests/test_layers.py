"""`reachbench` is built in layers, and a module imports only from its own layer or below.

Counted as in `test_import_graph`: every import, under `if TYPE_CHECKING:` and inside
functions too. The order is the architecture page's (docs/architecture.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.test_import_graph import PACKAGE_DIR, _write_package, module_graph

#: Lowest first. Packages on one line form one layer but are ordered among themselves too,
#: so that no two packages import each other.
LAYERS: list[list[str]] = [
    ["reachbench.envs"],
    ["reachbench.core"],
    ["reachbench.components"],
    ["reachbench.algorithms"],
    ["reachbench.runlog"],
    ["reachbench.store"],
    ["reachbench.execution"],
    ["reachbench.render", "reachbench.reports", "reachbench.tuning"],
    ["reachbench.cli"],
    ["reachbench.api", "reachbench.testing", "reachbench.benchmarks"],
]
#: Modules of the package root, outside the layers: what each may import.
ROOT_MODULES = {"reachbench": {"reachbench.envs"}, "reachbench.legacy_names": set()}
#: Nothing of the runtime imports these: they serve plugin authors, tests and benchmarks.
NOT_RUNTIME = {"reachbench.testing", "reachbench.benchmarks"}


def _rank(module: str, order: list[str]) -> int | None:
    for index, package in enumerate(order):
        if module == package or module.startswith(package + "."):
            return index
    return None


def layer_violations(graph: dict[str, set[str]], layers: list[list[str]], root_modules: dict[str, set[str]]) -> list[str]:
    """Each import that goes up the order (or into a package the layers do not name)."""
    order = [package for layer in layers for package in layer]
    problems = []
    for module, targets in sorted(graph.items()):
        if module in root_modules:
            allowed = root_modules[module]
            problems += [f"{module} imports {t}" for t in sorted(targets) if _rank(t, allowed) is None]
            continue
        rank = _rank(module, order)
        if rank is None:
            problems.append(f"{module} is in no layer")
            continue
        for target in sorted(targets):
            if target in root_modules:
                problems.append(f"{module} imports {target} (the package root)")
                continue
            target_rank = _rank(target, order)
            if target_rank is None or target_rank > rank:
                problems.append(f"{module} imports {target}, a higher layer")
    return problems


def test_every_import_goes_down_the_layers():
    problems = layer_violations(module_graph(PACKAGE_DIR), LAYERS, ROOT_MODULES)
    assert problems == [], "\n".join(problems)


def test_the_runtime_never_imports_the_testing_and_benchmark_tools():
    graph = module_graph(PACKAGE_DIR)
    runtime = {m: t for m, t in graph.items() if _rank(m, sorted(NOT_RUNTIME)) is None}
    offending = [
        f"{m} imports {t}" for m, ts in sorted(runtime.items()) for t in sorted(ts) if _rank(t, sorted(NOT_RUNTIME)) is not None
    ]
    assert offending == [], "\n".join(offending)


def test_every_package_and_module_of_reachbench_is_in_a_layer():
    packages = {f"reachbench.{path.name}" for path in PACKAGE_DIR.iterdir() if (path / "__init__.py").is_file()}
    packages |= {f"reachbench.{path.stem}" for path in PACKAGE_DIR.glob("*.py") if path.stem != "__init__"} - set(ROOT_MODULES)
    named = {package for layer in LAYERS for package in layer}
    assert packages == named


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        # core importing the runlog: upward
        ({"pkg/core/low.py": "from pkg.runlog import writer\n"}, ["pkg.core.low imports pkg.runlog.writer, a higher layer"]),
        # the same, hidden behind TYPE_CHECKING inside a function
        (
            {
                "pkg/core/low.py": "def f():\n    from typing import TYPE_CHECKING\n    if TYPE_CHECKING:\n        import pkg.runlog.writer\n"
            },
            ["pkg.core.low imports pkg.runlog.writer, a higher layer"],
        ),
        # downward and sideways within a package: allowed
        ({"pkg/runlog/reader.py": "from pkg.core import low\nfrom pkg.runlog import writer\n"}, []),
    ],
)
def test_the_check_fails_on_an_upward_import_and_passes_a_downward_one(tmp_path: Path, files, expected):
    base = {
        "pkg/__init__.py": "",
        "pkg/core/__init__.py": "",
        "pkg/core/low.py": "",
        "pkg/runlog/__init__.py": "",
        "pkg/runlog/writer.py": "from pkg.core import low\n",
    }
    package = _write_package(tmp_path, {**base, **files})
    layers = [["pkg.core"], ["pkg.runlog"]]
    assert layer_violations(module_graph(package), layers, {"pkg": set()}) == expected
