"""Turning pydantic validation errors into one-line messages that name where and what."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ValidationError

from harness.errors import ReachbenchError


def _key_path(loc: tuple[Any, ...]) -> str:
    return ".".join(str(part) for part in loc) or "<root>"


def describe_validation_error(error: ValidationError, model: type[BaseModel], where: str) -> str:
    """One line per problem: `<where>: key 'a.b': <what is wrong> (allowed: ...)`."""
    allowed = ", ".join(sorted(model.model_fields))
    lines = []
    for problem in error.errors():
        key = _key_path(problem["loc"])
        if problem["type"] == "extra_forbidden":
            lines.append(f"{where}: unknown key '{key}' (allowed: {allowed})")
        elif problem["type"] == "missing":
            lines.append(f"{where}: missing key '{key}'")
        else:
            got = problem.get("input")
            lines.append(f"{where}: key '{key}': {problem['msg']} (got {got!r})")
    return "; ".join(lines)


def validate(model: type[BaseModel], data: Any, where: str) -> Any:
    """`model.model_validate(data)`, raising ReachbenchError with a readable message."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ReachbenchError(f"{where}: expected a mapping of keys to values, got {data!r}")
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise ReachbenchError(describe_validation_error(error, model, where)) from None
