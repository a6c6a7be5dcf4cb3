"""Suite files: `load_suite` reads one, a plain suite file (`reachbench.core.suite_grid`: the
grid of runs it declares) or one that extends others (`reachbench.core.suite_extends`), and expands
it; the suite types are re-exported from here."""

from __future__ import annotations

from pathlib import Path

from reachbench.core.suite_extends import load_extending_suite
from reachbench.core.suite_grid import (
    SELECTABLE,
    AlgorithmEntry,
    IncludeEntry,
    Profile,
    Suite,
    SuiteFile,
    SuiteRun,
    check_utf8_text,
    expand_suite,
    matches,
    read_suite_data,
    read_suite_file,
)
from reachbench.core.validation import validate

__all__ = [
    "SELECTABLE",
    "AlgorithmEntry",
    "IncludeEntry",
    "Profile",
    "Suite",
    "SuiteFile",
    "SuiteRun",
    "check_utf8_text",
    "expand_suite",
    "load_suite",
    "matches",
    "read_suite_data",
    "read_suite_file",
]


def load_suite(path: str | Path, profile: str | None = None) -> Suite:
    """Read, validate and expand a suite file; raises ReachbenchError naming file and key."""
    path = Path(path)
    data = read_suite_data(path)
    if isinstance(data, dict) and "extends" in data:
        return load_extending_suite(path, data, profile)
    return expand_suite(path, validate(SuiteFile, data, str(path)), profile)
