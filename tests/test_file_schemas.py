"""The JSON Schemas of suite and study files: every file the repository ships validates, a
file the loader refuses is refused by the schema too, and the committed schemas and the
manual's reference page are what the models generate today."""

import copy
from pathlib import Path

import jsonschema
import pytest
import yaml

from reachbench.cli.file_schemas import reference_markdown, schema_text, study_schema, suite_schema
from reachbench.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
SUITE_FILES = sorted([*ROOT.glob("suites/**/*.yaml"), *ROOT.glob("examples/**/*.yaml")])
STUDY_FILES = sorted(ROOT.glob("suites/tune/*.yaml"))


@pytest.mark.parametrize("path", [p for p in SUITE_FILES if p not in STUDY_FILES], ids=lambda p: p.name)
def test_every_shipped_suite_file_validates(path):
    jsonschema.Draft202012Validator(suite_schema()).validate(yaml.safe_load(path.read_text()))


@pytest.mark.parametrize("path", STUDY_FILES, ids=lambda p: p.name)
def test_every_shipped_study_file_validates(path):
    jsonschema.Draft202012Validator(study_schema()).validate(yaml.safe_load(path.read_text()))


def _fig8():
    return yaml.safe_load((ROOT / "suites" / "paper" / "fig8.yaml").read_text())


def _unknown_key(d):
    d["colour"] = "red"


def _unknown_metric(d):
    d["claims"][0]["checks"][0]["metric"] = "luck"


def _bad_axis(d):
    d["figures"][0]["x"] = "time"


def _bad_budget(d):
    d["budget"] = {"steps": "many"}


def _bad_check_key(d):
    d["claims"][0]["checks"][0]["primry"] = True


@pytest.mark.parametrize("spoil", [_unknown_key, _unknown_metric, _bad_axis, _bad_budget, _bad_check_key])
def test_a_file_the_loader_refuses_the_schema_refuses(spoil):
    data = copy.deepcopy(_fig8())
    spoil(data)
    assert not jsonschema.Draft202012Validator(suite_schema()).is_valid(data)


def test_a_metric_may_be_written_by_name_or_with_its_parameters():
    validator = jsonschema.Draft202012Validator(suite_schema())
    data = _fig8()
    data["claims"][0]["checks"][0]["metric"] = "eval_success_auc"
    assert validator.is_valid(data)
    data["claims"][0]["checks"][0]["metric"] = {"name": "steps_to_success", "threshold": 0.8}
    assert validator.is_valid(data)


@pytest.mark.parametrize("kind", ["suite", "study"])
def test_the_committed_schemas_are_the_generated_ones(kind, capsys):
    assert main(["schema", kind]) == 0
    printed = capsys.readouterr().out
    assert printed == schema_text(kind)
    assert (ROOT / "schemas" / f"{kind}.schema.json").read_text() == printed, (
        f"schemas/{kind}.schema.json is out of date: reachbench schema {kind} > schemas/{kind}.schema.json"
    )


def test_the_manuals_file_reference_is_the_generated_one():
    assert (ROOT / "docs" / "file-reference.md").read_text() == reference_markdown(), (
        "docs/file-reference.md is out of date: python -m reachbench.cli.file_schemas > docs/file-reference.md"
    )
