"""`reachbench schema`: the JSON Schema of suite and study files."""

from __future__ import annotations

import argparse


def cmd_schema(args: argparse.Namespace) -> int:
    from reachbench.cli.file_schemas import schema_text  # the report's models: imported only when asked for

    print(schema_text(args.kind), end="")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `schema` subcommand."""
    schema = sub.add_parser(
        "schema",
        help="print the JSON Schema of suite files or study files (for editors)",
        description="Print the JSON Schema of suite files (plain or extending) or of study files, generated from "
        "the models that validate them. The repository keeps them as schemas/suite.schema.json and "
        "schemas/study.schema.json, for editors with a YAML language server (docs/suites.md says how).",
    )
    schema.add_argument("kind", choices=["suite", "study"], help="which file's schema")
    schema.set_defaults(handler=cmd_schema)
