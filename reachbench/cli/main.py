"""The `reachbench` command line: the parser of every subcommand, and `main`. Each group of
subcommands lives in a module of its own beside this one; the work lives in the layers below."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from reachbench.cli import (
    plugin_command,
    reference_command,
    report_command,
    run_command,
    schema_command,
    status_command,
    tune_command,
)
from reachbench.cli.common import DIRECTORY_FLAGS, TIME_LIMIT_EXIT, parse_assignments
from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import check_directory_path

__all__ = ["TIME_LIMIT_EXIT", "build_parser", "main", "parse_assignments", "version_text"]


def version_text() -> str:
    """The installed package version and the git commit of the code (when it is a checkout)."""
    from importlib.metadata import PackageNotFoundError, version

    from reachbench.core.provenance import git_commit

    try:
        installed = version("reachbench")
    except PackageNotFoundError:
        installed = "(not installed)"
    commit = git_commit()
    return f"reachbench {installed}" + ("" if commit == "unknown" else f" (commit {commit})")


class _VersionAction(argparse.Action):
    """`--version`, computed only when asked for: finding the commit runs git."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reachbench",
        description="Benchmark harness for goal-conditioned reaching (FetchReach), replicating "
        "'Model-based RL with DDPG for Arbitrarily Positional Reaching'. Every command that "
        "runs or reports the runs of suites or studies takes --results DIR; --out names outputs only; "
        "compare and reference take their directories as arguments.",
    )
    parser.add_argument("--version", action=_VersionAction, help="print the version and git commit, and exit")
    sub = parser.add_subparsers(dest="command", required=True)

    run_command.add_parsers(sub)
    status_command.add_parsers(sub)
    report_command.add_parsers(sub)
    tune_command.add_parsers(sub)
    plugin_command.add_parsers(sub)
    reference_command.add_parsers(sub)
    plugin_command.add_listing_parser(sub)
    schema_command.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    args = build_parser().parse_args(argv)
    try:
        for dest, flag in DIRECTORY_FLAGS.items():
            if getattr(args, dest, None):
                check_directory_path(Path(getattr(args, dest)), flag)
        return int(args.handler(args))
    except ReachbenchError as error:
        print(f"reachbench: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reachbench: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`reachbench status | head`): what it wanted it got. Point
        # stdout at /dev/null so that the interpreter's flush at exit does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
