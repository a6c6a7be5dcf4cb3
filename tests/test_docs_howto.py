"""The manual's how-to pages run as they are written: their suite file loads and their test
passes, so a reader who copies them gets what the page says."""

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _blocks(page: Path, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)


@pytest.mark.slow
def test_the_add_a_claim_how_to_holds_and_fails_as_it_says(tmp_path, monkeypatch):
    page = DOCS / "howto" / "add-a-claim.md"
    (suite,) = [block for block in _blocks(page, "yaml") if block.startswith("name: my-claims")]
    (test_code,) = _blocks(page, "python")
    (tmp_path / "my-claims.yaml").write_text(suite, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(test_code, str(page), "exec"), namespace)  # the page's own test, as a reader would run it
    namespace["test_h2_holds_when_td3_is_faster_and_fails_when_it_is_slower"](tmp_path)
    # And the other way round: the claim is not a test that cannot fail.
    assert namespace["verdict"](tmp_path / "equal", 6000) == "inconclusive"


def test_the_add_an_algorithm_how_to_suite_loads_with_its_figure(tmp_path):
    import textwrap

    from reachbench.core.suite import load_suite
    from reachbench.reports.report_spec import load_declarations

    page = DOCS / "plugins.md"
    (suite,) = [textwrap.dedent(b) for b in _blocks(page, "yaml") if textwrap.dedent(b).startswith("name: my-suite")]
    # The page's plugin is not installed here: a built-in stands in for it under its label.
    (tmp_path / "my-suite.yaml").write_text(suite.replace("name: my-algo", "name: oracle"), encoding="utf-8")
    loaded = load_suite(tmp_path / "my-suite.yaml")
    assert len(loaded.runs) == 4 and {run.title for run in loaded.runs} == {"mine", "random"}
    assert [figure.id for figure in load_declarations(loaded).figures] == ["mine"]
