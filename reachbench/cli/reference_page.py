"""The command line's reference page, `docs/cli-reference.md`, written from the parser itself,
so the manual says what `--help` says. `python -m reachbench.cli.reference_page` prints it;
tests/test_cli_reference.py fails when the committed page and the parser part."""

from __future__ import annotations

import argparse
import os

from reachbench.cli.main import build_parser

#: Help text is wrapped to this width, whatever the terminal it is generated in.
WIDTH = 100

HEADER = """# Command line reference

Every command's `--help`, generated from the parser (`python -m reachbench.cli.reference_page >
docs/cli-reference.md`). [The command line](cli.md) explains how the commands fit together.
"""


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return [(name, sub) for action in actions for name, sub in action.choices.items()]


def _sections(parser: argparse.ArgumentParser, path: str) -> list[str]:
    parts = [f"## `{path}`", "", "```text", parser.format_help().rstrip(), "```", ""]
    for name, sub in _subcommands(parser):
        parts += _sections(sub, f"{path} {name}")
    return parts


def cli_reference() -> str:
    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)  # argparse wraps help to $COLUMNS
    try:
        parser = build_parser()
        return "\n".join([HEADER, *_sections(parser, parser.prog)])
    finally:
        if previous is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = previous


if __name__ == "__main__":
    print(cli_reference(), end="")
