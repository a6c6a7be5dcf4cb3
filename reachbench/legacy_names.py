"""Where the modules of the old top-level packages `harness` and `algorithms` went.

Those packages are kept for one release as aliases: `import harness.run` gives the module
`reachbench.execution.single_run` itself (one module object, so isinstance checks and old
pickles, snapshots among them, keep working), with a FutureWarning.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from types import ModuleType

#: Old module -> new module; the longest old prefix of a name decides.
MOVES: dict[str, str] = {
    "harness": "reachbench",
    "harness.errors": "reachbench.core.errors",
    "harness.contract": "reachbench.core.contract",
    "harness.config": "reachbench.core.config",
    "harness.protocol": "reachbench.core.protocol",
    "harness.validation": "reachbench.core.validation",
    "harness.registry": "reachbench.core.algorithm_registry",
    "harness.algorithm": "reachbench.core.algorithm",
    "harness.devices": "reachbench.core.devices",
    "harness.digest": "reachbench.core.digest",
    "harness.env_state": "reachbench.core.env_state",
    "harness.provenance": "reachbench.core.provenance",
    "harness.suite": "reachbench.core.suite",
    "harness.suite_extends": "reachbench.core.suite_extends",
    "harness.suite_grid": "reachbench.core.suite_grid",
    "harness.envs": "reachbench.envs",
    "harness.envs.spec": "reachbench.envs.env_spec",
    "harness.envs.learned": "reachbench.components.learned_env",
    "harness.models": "reachbench.components.models",
    "harness.planning": "reachbench.components.planning",
    "algorithms": "reachbench.algorithms",
    "algorithms.td3_learner": "reachbench.components.td3_learner",
    "algorithms.td3_agent": "reachbench.components.td3_agent",
    "algorithms.replay": "reachbench.components.replay",
    "algorithms.env_info": "reachbench.components.env_info",
    "harness.runlog": "reachbench.runlog",
    "harness.store": "reachbench.store.results_dir",
    "harness.snapshot": "reachbench.store.snapshot",
    "harness.reference_logs": "reachbench.store.reference_logs",
    "harness.run": "reachbench.execution.single_run",
    "harness.runner": "reachbench.execution.suite_runner",
    "harness.executors": "reachbench.execution.executors",
    "harness.ray_executor": "reachbench.execution.ray_executor",
    "harness.estimate": "reachbench.execution.estimate",
    "harness.progress": "reachbench.execution.progress",
    "harness.time_limit": "reachbench.execution.time_limit",
    "harness.checkpoint": "reachbench.execution.checkpoint",
    "harness.machine_speed": "reachbench.execution.machine_speed",
    "harness.reference_rates": "reachbench.execution.reference_rates",
    "harness.render": "reachbench.render",
    "harness.reports": "reachbench.reports",
    "harness.reports.render": "reachbench.reports.plots",
    "harness.reports.spec": "reachbench.reports.report_spec",
    "harness.reports.synthetic": "reachbench.testing.synthetic_logs",
    "harness.tuning": "reachbench.tuning",
    "harness.tuning.spec": "reachbench.tuning.study_spec",
    "harness.cli": "reachbench.cli.main",
    "harness.cli_reference": "reachbench.cli.reference_page",
    "harness.file_schemas": "reachbench.cli.file_schemas",
    "harness.scaffold": "reachbench.cli.scaffold",
}


def new_name(old: str) -> str:
    """The module (or attribute path) that `old` names now; `old` itself if it never moved."""
    parts = old.split(".")
    for count in range(len(parts), 0, -1):
        head = ".".join(parts[:count])
        if head in MOVES:
            return ".".join([MOVES[head], *parts[count:]])
    return old


class _AliasLoader(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self._target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self._target)
        self._spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the module is the already imported new one. The import system
        has just given it the alias's spec; it keeps its own."""
        module.__spec__ = self._spec


class _MovedFinder(importlib.abc.MetaPathFinder):
    def __init__(self, root: str) -> None:
        self.root = root

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> importlib.machinery.ModuleSpec | None:
        if not fullname.startswith(self.root + "."):
            return None
        new = new_name(fullname)
        if new == fullname or importlib.util.find_spec(new) is None:
            return None
        return importlib.util.spec_from_loader(fullname, _AliasLoader(new))


def alias_old_package(root: str) -> None:
    """Make `root.x.y` import as the module it moved to, and warn once that it moved."""
    warnings.warn(
        f"the package '{root}' is now part of 'reachbench' ({root} -> {new_name(root)}); the old name stays for one release",
        FutureWarning,
        stacklevel=3,
    )
    if not any(isinstance(finder, _MovedFinder) and finder.root == root for finder in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder(root))
