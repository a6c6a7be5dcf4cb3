"""JSON Schemas of the files a user writes: suite files (plain or extending) and study files,
generated from the pydantic models that validate them, with their field descriptions. A YAML
language server given `schemas/suite.schema.json` completes and checks a suite file as it is
typed (`# yaml-language-server: $schema=...` on its first line)."""

from __future__ import annotations

import json
from typing import Any

from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from reachbench.core.suite_extends import ExtendingSuiteFile
from reachbench.core.suite_grid import SuiteFile
from reachbench.reports.metrics import metric_names
from reachbench.reports.report_spec import ClaimSpec, FigureExtension, FigureSpec
from reachbench.tuning.study_spec import StudyFile

DRAFT = "https://json-schema.org/draft/2020-12/schema"


def _ref(name: str) -> dict[str, str]:
    return {"$ref": f"#/$defs/{name}"}


def _definitions(models: list[type[BaseModel]]) -> dict[str, Any]:
    _, schema = models_json_schema([(model, "validation") for model in models], ref_template="#/$defs/{model}")
    return dict(schema["$defs"])


def _metric_by_name(defs: dict[str, Any]) -> None:
    """A metric may be written as its bare name (`metric: eval_success_auc`), which the models
    accept before validating: the schema says so."""
    if "MetricSpec" in defs:
        defs["MetricSpecFields"] = defs.pop("MetricSpec")
        text = json.dumps(defs).replace('"#/$defs/MetricSpec"', '"#/$defs/MetricSpecFields"')
        defs.clear()
        defs.update(json.loads(text))
        defs["MetricSpec"] = {"anyOf": [{"type": "string", "enum": list(metric_names())}, _ref("MetricSpecFields")]}
        for definition in defs.values():
            for field in definition.get("properties", {}).values():
                if field.get("$ref") == "#/$defs/MetricSpecFields":
                    field["$ref"] = "#/$defs/MetricSpec"
                for option in field.get("anyOf", []):
                    if option.get("$ref") == "#/$defs/MetricSpecFields":
                        option["$ref"] = "#/$defs/MetricSpec"


def suite_schema() -> dict[str, Any]:
    """A suite file: the grid of runs (`SuiteFile`) or a suite that extends one
    (`ExtendingSuiteFile`), with the figures and claims the report reads."""
    defs = _definitions([SuiteFile, ExtendingSuiteFile, FigureSpec, FigureExtension, ClaimSpec])
    defs["SuiteFile"]["properties"]["figures"]["items"] = _ref("FigureSpec")
    defs["SuiteFile"]["properties"]["claims"]["items"] = _ref("ClaimSpec")
    extending = defs["ExtendingSuiteFile"]["properties"]
    extending["figures"]["items"] = {"anyOf": [_ref("FigureSpec"), _ref("FigureExtension")]}
    extending["claims"]["items"] = _ref("ClaimSpec")
    extending["extends"] = {
        "anyOf": [{"type": "string"}, extending["extends"]],
        "description": extending["extends"].get("description", ""),
    }
    _metric_by_name(defs)
    return {
        "$schema": DRAFT,
        "title": "reachbench suite file",
        "description": "A grid of runs with its profiles, figures and claims, or a suite that extends one (`extends:`).",
        "anyOf": [_ref("SuiteFile"), _ref("ExtendingSuiteFile")],
        "$defs": defs,
    }


def study_schema() -> dict[str, Any]:
    """An optuna study file (`reachbench tune`)."""
    defs = _definitions([StudyFile])
    _metric_by_name(defs)
    return {"$schema": DRAFT, "title": "reachbench study file", **_ref("StudyFile"), "$defs": defs}


SCHEMAS = {"suite": suite_schema, "study": study_schema}


def schema_text(kind: str) -> str:
    return json.dumps(SCHEMAS[kind](), indent=2, sort_keys=True) + "\n"


def _type_text(field: dict[str, Any]) -> str:
    if "$ref" in field:
        return f"[{field['$ref'].rsplit('/', 1)[-1]}](#{field['$ref'].rsplit('/', 1)[-1].lower()})"
    if "enum" in field:
        return " | ".join(f"`{value}`" for value in field["enum"])
    if "const" in field:
        return f"`{field['const']}`"
    if "anyOf" in field:
        return " or ".join(_type_text(option) for option in field["anyOf"])
    kind = field.get("type", "any")
    if kind == "array":
        items = field.get("items") or field.get("prefixItems")
        if isinstance(items, list):
            return "[" + ", ".join(_type_text(item) for item in items) + "]"
        return f"list of {_type_text(items)}" if items else "list"
    if kind == "object" and isinstance(field.get("additionalProperties"), dict):
        return f"map of {_type_text(field['additionalProperties'])}"
    return str(kind)


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def reference_markdown() -> str:
    """The manual's page of every key of suite and study files, from their schemas."""
    lines = [
        "# Suite and study file reference",
        "",
        "Every key of a suite file and a study file, generated from their JSON Schemas",
        "(`reachbench schema suite|study`, kept in `schemas/`; `python -m reachbench.cli.file_schemas >",
        "docs/file-reference.md` writes this page). [Suite files](suites.md) explains how they fit together.",
        "",
    ]
    for title, schema in (("Suite files", suite_schema()), ("Study files", study_schema())):
        lines += [f"## {title}", ""]
        for name, definition in sorted(schema["$defs"].items()):
            properties = definition.get("properties")
            if not properties:
                if "anyOf" in definition:
                    lines += [f"### {name}", "", f"One of: {_type_text(definition)}.", ""]
                continue
            lines += [f"### {name}", ""]
            if definition.get("description"):
                lines += [_cell(definition["description"]), ""]
            required = set(definition.get("required", []))
            lines += ["| key | type | default | description |", "|---|---|---|---|"]
            for key, field in properties.items():
                default = "required" if key in required else (f"`{json.dumps(field['default'])}`" if "default" in field else "")
                lines.append(
                    f"| `{key}` | {_cell(_type_text(field))} | {_cell(default)} | {_cell(field.get('description', ''))} |"
                )
            lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    print(reference_markdown(), end="")
