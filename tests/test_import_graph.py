"""`reachbench/` has no import cycle, counting imports made only for type checking.

A cycle hidden behind `if TYPE_CHECKING:` still ties the modules together: none can be read,
tested or replaced alone, and turning one annotation into a runtime import breaks the
import. The contract's shared types live in `reachbench.core.contract`, below every other module.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import gymnasium as gym
import pytest

import reachbench
import reachbench.core.algorithm
import reachbench.core.contract
import reachbench.core.protocol
from reachbench.core.contract import AlgorithmLog, RealEnv
from reachbench.core.protocol import RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.runlog.writer import TrainingLog

PACKAGE_DIR = Path(reachbench.__file__).parent
#: The modules that once formed one import circle: the contract layer.
CONTRACT_MODULES = [
    "reachbench.core.algorithm",
    "reachbench.core.config",
    "reachbench.core.protocol",
    "reachbench.core.algorithm_registry",
    "reachbench.runlog.writer",
]


def _module_names(package_dir: Path) -> dict[str, Path]:
    names: dict[str, Path] = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(package_dir.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _imported_names(module: str, path: Path, modules: set[str]) -> set[str]:
    """Every dotted name `module` imports anywhere in its source: at the top, under
    `if TYPE_CHECKING:` and inside functions alike. `from a import b` names `a.b` when that
    is a module, else `a` (b is then a name defined in `a`)."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = package[: len(package) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                names.add(submodule if submodule in modules else base)
    return names


def module_graph(package_dir: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports. An import of `a.b.c` is an edge to the
    longest of `a.b.c`, `a.b`, `a` that is a module of the package. Importing a submodule
    also runs its parent packages' `__init__`, but that is not counted as an edge: a package
    always runs before its submodules, and counting it would make every package a cycle."""
    modules = _module_names(package_dir)
    graph: dict[str, set[str]] = {}
    for module, path in modules.items():
        targets: set[str] = set()
        for name in _imported_names(module, path, set(modules)):
            parts = name.split(".")
            while parts and ".".join(parts) not in modules:
                parts.pop()
            if parts and ".".join(parts) != module:
                targets.add(".".join(parts))
        graph[module] = targets
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one module (Tarjan's
    algorithm, iterative so a deep package cannot hit the recursion limit), each sorted."""
    order: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []
    for root in sorted(graph):
        if root in order:
            continue
        work = [(root, iter(sorted(graph[root])))]
        order[root] = low[root] = len(order)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in order:
                    order[child] = low[child] = len(order)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], order[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == order[node]:
                component: list[str] = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    components.append(sorted(component))
    return sorted(components)


def _describe(graph: dict[str, set[str]], cycles: list[list[str]]) -> str:
    lines = []
    for cycle in cycles:
        lines.append("cycle: " + ", ".join(cycle))
        lines += [f"  {module} imports {', '.join(sorted(graph[module] & set(cycle)))}" for module in cycle]
    return "\n".join(lines)


def _write_package(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "pkg"


def test_the_detector_finds_a_cycle_behind_type_checking_and_relative_imports(tmp_path):
    package = _write_package(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/low.py": "import numpy\nfrom pkg.sub import helper\n",
            "pkg/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.sub.b import B\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/b.py": "from ..c import C\nfrom . import d\n",
            "pkg/c.py": "def f():\n    import pkg.a\nfrom pkg import low\n",
            "pkg/sub/d.py": "from pkg.low import thing\n",
        },
    )
    graph = module_graph(package)
    assert graph["pkg.a"] == {"pkg.sub.b"}
    assert graph["pkg.sub.b"] == {"pkg.c", "pkg.sub.d"}
    assert graph["pkg.c"] == {"pkg.a", "pkg.low"}
    assert graph["pkg.sub.d"] == {"pkg.low"}
    assert graph["pkg.low"] == {"pkg.sub"}
    assert import_cycles(graph) == [["pkg.a", "pkg.c", "pkg.sub.b"]]


def test_the_contract_modules_import_in_one_direction():
    graph = module_graph(PACKAGE_DIR)
    for module in CONTRACT_MODULES:
        assert module in graph, f"{module} is gone; update CONTRACT_MODULES"
    involved = [cycle for cycle in import_cycles(graph) if set(cycle) & set(CONTRACT_MODULES)]
    assert involved == [], _describe(graph, involved)
    # The shared types sit below every other module.
    assert graph["reachbench.core.contract"] == set()
    assert "reachbench.core.contract" in graph["reachbench.core.algorithm"]
    assert "reachbench.core.contract" in graph["reachbench.core.protocol"]


def test_the_package_has_no_import_cycle_at_all():
    graph = module_graph(PACKAGE_DIR)
    cycles = import_cycles(graph)
    assert cycles == [], _describe(graph, cycles)


@pytest.mark.parametrize(
    ("module", "name"),
    [
        (reachbench.core.algorithm, "Observation"),
        (reachbench.core.protocol, "Observation"),
        (reachbench.core.protocol, "EpisodeRecord"),
        (reachbench.core.protocol, "EvalEpisode"),
        (reachbench.core.protocol, "EvalResult"),
    ],
)
def test_the_shared_types_are_re_exported_not_copied(module, name):
    assert getattr(module, name) is getattr(reachbench.core.contract, name)
    assert name in module.__all__


def _members(protocol: type) -> set[str]:
    declared = set(vars(protocol)) | set(getattr(protocol, "__annotations__", {}))
    return {name for name in declared if not name.startswith("_")}


def _check_conforms(protocol: type, implementation: object) -> None:
    for name in sorted(_members(protocol)):
        assert hasattr(implementation, name), f"{type(implementation).__name__} lacks {protocol.__name__}.{name}"
        declared = vars(protocol).get(name)
        if inspect.isfunction(declared):
            expected = [(p.name, p.kind) for p in inspect.signature(declared).parameters.values()]
            owner = implementation if isinstance(implementation, type) else type(implementation)
            actual = [(p.name, p.kind) for p in inspect.signature(getattr(owner, name)).parameters.values()]
            assert actual == expected, f"{name}: {actual} is not {protocol.__name__}'s {expected}"


def test_the_recorder_is_the_contract_s_real_env():
    assert issubclass(RealStepRecorder, RealEnv) and issubclass(RealEnv, gym.Wrapper)
    assert not inspect.isabstract(RealStepRecorder)
    recorder = RealStepRecorder(make_env(EnvSpec()), budget_steps=1, on_episode=lambda record: None)
    try:
        assert _members(RealEnv) == {"actor", "real_steps", "count_virtual"}
        _check_conforms(RealEnv, recorder)
        assert (recorder.actor, recorder.real_steps) == ("policy", 0)
    finally:
        recorder.close()


def test_the_training_log_is_what_the_contract_says():
    assert _members(AlgorithmLog) == {"losses", "model"}
    _check_conforms(AlgorithmLog, TrainingLog)
