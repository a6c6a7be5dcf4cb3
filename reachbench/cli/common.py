"""What the subcommands share: flag types, the results flag, loading suites, exit statuses."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import yaml

from reachbench.core.errors import ReachbenchError
from reachbench.execution.checkpoint import parse_checkpoint_every

#: `run`'s exit status when a time limit held runs back (EX_TEMPFAIL: call again to go on).
TIME_LIMIT_EXIT = 75


def parse_assignments(text: str, flag: str) -> dict[str, Any]:
    """`a=1,b=[64,64],c=x` -> {'a': 1, 'b': [64, 64], 'c': 'x'}; values parse as YAML scalars/lists."""
    pairs, depth, current = [], 0, ""
    for char in text:
        depth += char in "[{"
        depth -= char in "]}"
        if char == "," and depth == 0:
            pairs.append(current)
            current = ""
        else:
            current += char
    pairs.append(current)
    result: dict[str, Any] = {}
    for pair in filter(None, (p.strip() for p in pairs)):
        key, sep, raw = pair.partition("=")
        if not sep or not key.strip():
            raise ReachbenchError(f"{flag}: expected KEY=VALUE, got {pair!r}")
        try:
            result[key.strip()] = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            raise ReachbenchError(f"{flag}: cannot parse the value of {key.strip()!r}: {raw!r}") from None
    return result


def checkpoint_every_flag(text: str) -> float | None:
    try:
        return parse_checkpoint_every(text)
    except ReachbenchError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def merge_assignments(values: list[str] | None, flag: str) -> dict[str, Any]:
    merged: dict[str, Any] = {}
    for value in values or []:
        merged.update(parse_assignments(value, flag))
    return merged


def load_suites(args: argparse.Namespace) -> list:
    """Load and validate suites, their figure and claim declarations included."""
    from reachbench.core.suite import load_suite
    from reachbench.reports.report_spec import load_declarations

    suites = [load_suite(path, args.profile) for path in args.suites]
    for suite in suites:
        load_declarations(suite)
    return suites


class DeprecatedResultsAlias(argparse.Action):
    """The old `--out` of `run` and `status`: still sets the results directory, with a
    warning; `--out` now names outputs only (report directories)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, *args: Any) -> None:
        print(f"reachbench: warning: {parser.prog} --out is deprecated; use --results", file=sys.stderr)
        setattr(namespace, self.dest, values)


#: The report's log manifest, from the repository's root (`reference verify`, `pack`).
MANIFEST_PATH = Path("reports/paper/data/logs.csv")


#: Flags naming a directory a command creates or writes into, by their dest.
DIRECTORY_FLAGS = {"results": "--results", "out": "--out", "dir": "--dir"}


RESULTS_HELP = "results directory holding the run logs (default: results)"


def add_results_flag(parser: argparse.ArgumentParser, deprecated_out: bool = False) -> None:
    parser.add_argument("--results", default="results", help=RESULTS_HELP)
    if deprecated_out:
        parser.add_argument("--out", dest="results", action=DeprecatedResultsAlias, help=argparse.SUPPRESS)
