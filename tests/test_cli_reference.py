"""The manual's command line reference is the parser's own help, regenerated when it changes."""

from pathlib import Path

from reachbench.cli.reference_page import cli_reference

PAGE = Path(__file__).resolve().parent.parent / "docs" / "cli-reference.md"


def test_the_committed_reference_is_the_parsers_help():
    assert PAGE.read_text(encoding="utf-8") == cli_reference(), (
        "docs/cli-reference.md is out of date: python -m reachbench.cli.reference_page > docs/cli-reference.md"
    )


def test_it_covers_every_command_and_reference_subcommand():
    text = cli_reference()
    for command in (
        "run",
        "status",
        "report",
        "tune",
        "tune-report",
        "new-algorithm",
        "compare",
        "algorithms",
        "reference pull",
        "reference verify",
        "reference save",
        "reference pack",
        "reference new",
    ):
        assert f"## `reachbench {command}`" in text
