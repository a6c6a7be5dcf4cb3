"""`reachbench algorithms` and `reachbench new-algorithm`: the registered algorithms, and a new plugin."""

from __future__ import annotations

import argparse
import sys
import typing
from pathlib import Path


def cmd_algorithms(args: argparse.Namespace) -> int:
    from reachbench.core.algorithm_registry import load_all

    loaded, problems = load_all()
    for name, cls in sorted(loaded.items()):
        print(f"{name}: {summary_line(cls.__doc__)}")
        for field_name, info in cls.Config.flat_fields().items():
            annotation = type_text(info.annotation)
            note = f"  # {info.description}" if info.description else ""
            print(f"    {field_name}: {annotation} = {info.get_default(call_default_factory=True)!r}{note}")
    for problem in problems:
        print(f"{problem.name}: BROKEN: {problem.reason}")
    return 1 if problems and not loaded else 0


def summary_line(doc: str | None) -> str:
    """A docstring's first paragraph as one line (it may wrap over several source lines)."""
    paragraph = (doc or "").strip().split("\n\n")[0]
    return " ".join(line.strip() for line in paragraph.splitlines())


def type_text(annotation: object) -> str:
    """`bool`, `Literal['cpu', 'cuda', 'auto']`, `list[int]`: what a suite may write."""
    if typing.get_origin(annotation) is typing.Literal:
        return "Literal[" + ", ".join(repr(value) for value in typing.get_args(annotation)) + "]"
    if typing.get_origin(annotation) is None and hasattr(annotation, "__name__"):
        return annotation.__name__  # type: ignore[union-attr]
    return str(annotation).replace("typing.", "")


def cmd_new_algorithm(args: argparse.Namespace) -> int:
    from reachbench.cli.scaffold import write_plugin_skeleton

    root = write_plugin_skeleton(args.name, Path(args.dir))
    print(f"wrote {root}")
    # This interpreter's pip and pytest: a bare `pip` may belong to another environment.
    python = Path(sys.executable)
    print(f"install it with `{python} -m pip install -e {root}`, then run `{python} -m pytest {root / 'tests'}`")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `new-algorithm` subcommand."""
    new = sub.add_parser(
        "new-algorithm",
        help="write a ready-to-install plugin package skeleton for a new algorithm",
        description="Write a plugin package for algorithm NAME: a pyproject with the reachbench.algorithms "
        "entry point, the algorithm class with a typed config, and a test (see docs/plugins.md).",
    )
    new.add_argument("name", help="algorithm name as used in suites, e.g. my-algo")
    new.add_argument("--dir", default=".", help="parent directory of the new package (default: .)")
    new.set_defaults(handler=cmd_new_algorithm)


def add_listing_parser(sub: argparse._SubParsersAction) -> None:
    """The `algorithms` subcommand."""
    algos = sub.add_parser(
        "algorithms",
        help="list registered algorithms with their config fields and defaults",
        description="List every algorithm registered through the reachbench.algorithms entry points, with "
        "each config field's type and default; a plugin that fails to load is listed as BROKEN with the reason.",
    )
    algos.set_defaults(handler=cmd_algorithms)
