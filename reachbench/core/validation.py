"""Turning pydantic validation errors into one-line messages that name where and what."""

from __future__ import annotations

import inspect
import typing
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from reachbench.core.errors import ReachbenchError


def key_path(loc: tuple[Any, ...] | list[Any]) -> str:
    """('algorithms', 1, 'name') -> 'algorithms[1].name'."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "<root>"


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    if inspect.isclass(annotation) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]


def _model_at(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel]:
    """The (nested) model that owns the last key of `loc`, to list its allowed keys."""
    current = model
    for part in loc[:-1]:
        field = current.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            continue
        nested = _models_in(field.annotation)
        if nested:
            current = nested[0]
    return current


def describe_validation_error(error: ValidationError, model: type[BaseModel], where: str) -> str:
    """One clause per problem: `<where>: key 'a.b': <what is wrong> (allowed: ...)`."""
    clauses = []
    # A config that nests parts names its keys flat, as a suite file writes them.
    flat_key = getattr(model, "flat_key", lambda loc: loc)
    flat_fields = getattr(model, "flat_fields", None)
    for problem in error.errors():
        loc = flat_key(tuple(problem["loc"]))
        key = key_path(loc)
        if problem["type"] == "extra_forbidden":
            owner = _model_at(model, loc)
            allowed = ", ".join(flat_fields() if owner is model and flat_fields is not None else owner.model_fields)
            clauses.append(f"{where}: unknown key '{key}' (allowed: {allowed})")
        elif problem["type"] == "missing":
            clauses.append(f"{where}: missing key '{key}'")
        else:
            message = problem["msg"].removeprefix("Value error, ")
            clauses.append(f"{where}: key '{key}': {message} (got {problem.get('input')!r})")
    return "; ".join(clauses)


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


def read_yaml(path: Path, what: str) -> Any:
    """The parsed YAML of `path`; unreadable files and syntax errors (with their line) are
    one-line errors naming the file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise ReachbenchError(f"{path}: cannot read {what} ({error.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else str(path)
        problem = getattr(error, "problem", None) or str(error)
        raise ReachbenchError(f"{where}: YAML syntax error: {problem}") from None


def check_directory_path(path: Path, flag: str) -> None:
    """A directory that a command creates or writes into: a file where it (or a folder above
    it) should be is a one-line error naming both, rather than mkdir's traceback."""
    for place in (path, *path.parents):
        if place.exists():
            if place.is_dir():
                return
            where = "exists and is not a directory" if place == path else f"{place} is a file, not a directory"
            raise ReachbenchError(f"{flag} {path}: {where}")
