"""Algorithms found through the `reachbench.algorithms` entry-point group.

Built-ins and third-party plugins register the same way; nothing is patched at import.
A plugin that fails to load is reported by name and never hides the others.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

from reachbench.core.algorithm import Algorithm, AlgorithmConfig
from reachbench.core.errors import ReachbenchError

ENTRY_POINT_GROUP = "reachbench.algorithms"


class PluginError(ReachbenchError):
    """A registered algorithm that cannot be used: it fails to import or breaks the contract."""


@dataclass(frozen=True)
class PluginProblem:
    name: str
    reason: str


def _provider(point: EntryPoint) -> str:
    dist = point.dist.metadata["Name"] if point.dist is not None else "an unknown distribution"
    return f"{dist} ({point.value})"


def _registrations() -> dict[str, list[EntryPoint]]:
    """Every entry point of the group by name; one name registered by two different
    distributions or classes is ambiguous, and using either silently would be wrong."""
    found: dict[str, list[EntryPoint]] = {}
    for point in entry_points(group=ENTRY_POINT_GROUP):
        same = found.setdefault(point.name, [])
        if all(_provider(point) != _provider(other) for other in same):
            same.append(point)
    return found


def _entry_points() -> dict[str, EntryPoint]:
    return {name: points[0] for name, points in _registrations().items()}


def available_names() -> list[str]:
    return sorted(_entry_points())


def _check_contract(name: str, obj: object) -> type[Algorithm]:
    if not (inspect.isclass(obj) and issubclass(obj, Algorithm)):
        raise PluginError(f"plugin '{name}': {obj!r} is not a subclass of reachbench.core.algorithm.Algorithm")
    if inspect.isabstract(obj):
        missing = ", ".join(sorted(obj.__abstractmethods__))
        raise PluginError(f"plugin '{name}': does not implement {missing}")
    config = getattr(obj, "Config", None)
    if config is AlgorithmConfig or not (inspect.isclass(config) and issubclass(config, AlgorithmConfig)):
        raise PluginError(f"plugin '{name}': lacks a config (set `Config` to a subclass of AlgorithmConfig)")
    return obj


def load_algorithm(name: str) -> type[Algorithm]:
    """The algorithm class registered as `name`, checked against the contract."""
    points = _entry_points()
    if name not in points:
        available = ", ".join(sorted(points)) or "none"
        raise ReachbenchError(f"unknown algorithm '{name}' (available: {available})")
    registered = _registrations()[name]
    if len(registered) > 1:
        providers = " and ".join(_provider(point) for point in registered)
        raise PluginError(f"plugin '{name}': registered twice, by {providers}; uninstall or rename one")
    try:
        obj = points[name].load()
    except Exception as error:  # a broken plugin must not take the harness down
        raise PluginError(f"plugin '{name}' failed to import: {type(error).__name__}: {error}") from None
    return _check_contract(name, obj)


def algorithm_source(name: str) -> dict[str, str]:
    """Which entry point, distribution and version provide `name`: a plugin's results are only
    reproducible with the plugin's own version, which the harness's versions do not tell."""
    point = _entry_points().get(name)
    if point is None:
        return {}
    dist = point.dist
    return {
        "entry_point": point.value,
        "distribution": dist.metadata["Name"] if dist is not None else "unknown",
        "version": dist.version if dist is not None else "unknown",
    }


def load_all() -> tuple[dict[str, type[Algorithm]], list[PluginProblem]]:
    """Every registered algorithm that loads, and a problem entry for each that does not."""
    loaded: dict[str, type[Algorithm]] = {}
    problems: list[PluginProblem] = []
    for name in available_names():
        try:
            loaded[name] = load_algorithm(name)
        except ReachbenchError as error:
            problems.append(PluginProblem(name, str(error)))
    return loaded, problems
