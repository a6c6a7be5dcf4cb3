"""Suites that extend a suite: `extends: <suite file>` (or a list of them).

An extending suite has the extended suite's runs, figures and claims, and adds rows
(`algorithms:`), curves in the extended figures' panels, figures and claims of its own. The
protocol (env, seeds, budget, evaluation, profiles, exclude, include) is the extended
suite's and cannot be set here: the new rows run under the same budget, evaluation and seeds,
and every run of the extended suite keeps its id, so that pointing `--results` at the
extended suite's logs computes only the new rows.

An `extends` path is read relative to the directory of the file that says it (absolute paths
as they are): a suite file means the same wherever the command runs. Several extended suites
must share one protocol; an extended suite may itself extend another.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite_grid import (
    AlgorithmEntry,
    Profile,
    Scalar,
    Suite,
    SuiteFile,
    expand_suite,
    read_suite_data,
)
from reachbench.core.validation import validate

#: What an extending suite takes from the suite it extends and may not set itself.
PROTOCOL_KEYS = ("env", "seeds", "budget", "evaluation", "profiles", "include")
#: The claim family of an extending suite's claims (`reachbench.reports.report_spec.FAMILIES`).
EXTENSION_FAMILY = "extension"


class ExtendingSuiteFile(BaseModel):
    """A suite file with `extends:`: rows, figures and claims; the protocol comes from the extended suite."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    extends: list[str] = Field(min_length=1, description="suite files, relative to this file's directory")
    algorithms: list[AlgorithmEntry] = Field(default=[], description="the new rows")
    exclude: list[dict[str, Scalar]] = Field(
        default=[], description="drop combinations of the new rows (never a run of the extended suite)"
    )
    figures: list[dict[str, Any]] = Field(
        default=[], description="figures of its own, or {extend: <figure id>, panel: <title or index>, curves: [...]}"
    )
    claims: list[dict[str, Any]] = []

    @field_validator("extends", mode="before")
    @classmethod
    def _one_or_a_list(cls, value: Any) -> Any:
        return [value] if isinstance(value, str) else value


def load_extending_suite(path: Path, data: dict[str, Any], profile: str | None = None, chain: tuple[Path, ...] = ()) -> Suite:
    """Expand the extending suite file at `path` (its parsed YAML `data`) under `profile`.
    `chain` holds the files that extend this one, to refuse a cycle."""
    for key in PROTOCOL_KEYS:
        if key in data:
            raise ReachbenchError(
                f"{path}: '{key}' cannot be set in a suite that extends another: the protocol (env, seeds, budget, "
                f"evaluation, profiles, include) is the extended suite's, so that its runs keep their ids and the "
                f"new rows run under the same budget, evaluation and seeds"
            )
    extending = validate(ExtendingSuiteFile, data, str(path))
    bases = [
        _load_base(base, profile, (*chain, path))
        for base in _extended_paths(path, extending.extends, single=isinstance(data["extends"], str), chain=chain)
    ]
    _check_one_protocol(path, bases)
    _check_new_labels(path, extending, bases)
    suite_file, origins = _merged_file(path, extending, bases)
    suite = expand_suite(path, suite_file, profile, origins).model_copy(update={"extends": bases})
    _check_extended_runs_kept(path, suite, bases)
    return suite


def _extended_paths(path: Path, texts: list[str], single: bool, chain: tuple[Path, ...]) -> list[Path]:
    found = []
    for index, text in enumerate(texts):
        key = "extends" if single else f"extends[{index}]"
        # Lexically normalised, so that messages name `suites/paper/fig8.yaml`, not `examples/x/../../suites/...`.
        candidate = Path(os.path.normpath(Path(text) if Path(text).is_absolute() else path.parent / text))
        if not candidate.is_file():
            raise ReachbenchError(
                f"{path}: {key}: no suite file {text!r} (an extends path is relative to the directory of the file "
                f"that names it: looked for {candidate})"
            )
        if candidate.resolve() in {p.resolve() for p in (*chain, path)}:
            raise ReachbenchError(f"{path}: {key}: {text!r} extends, directly or through others, {path} itself")
        found.append(candidate)
    return found


def _load_base(path: Path, profile: str | None, chain: tuple[Path, ...]) -> Suite:
    data = read_suite_data(path)
    if isinstance(data, dict) and "extends" in data:
        return load_extending_suite(path, data, profile, chain)
    return expand_suite(path, validate(SuiteFile, data, str(path)), profile)


def _protocol(suite_file: SuiteFile) -> dict[str, Any]:
    """What the rows of several extended suites would all run under; each suite's own
    `exclude` lists name its own rows, so they are merged rather than compared."""
    return {
        "env": suite_file.env,
        "seeds": suite_file.seeds,
        "budget": suite_file.budget,
        "evaluation": suite_file.evaluation,
        "profiles": {name: p.model_dump(exclude={"exclude"}) for name, p in suite_file.profiles.items()},
    }


def _check_one_protocol(path: Path, bases: list[Suite]) -> None:
    first = _protocol(bases[0].file)
    for other in bases[1:]:
        theirs = _protocol(other.file)
        for key, value in first.items():
            if theirs[key] != value:
                raise ReachbenchError(
                    f"{path}: extends: {bases[0].path} and {other.path} differ in '{key}'; the suites one file extends "
                    f"must share one protocol (env, seeds, budget, evaluation and the profiles' settings), which its "
                    f"rows then run under"
                )


def _check_new_labels(path: Path, extending: ExtendingSuiteFile, bases: list[Suite]) -> None:
    """A new row under an extended row's label would slip into that row's curves and claims."""
    owners = {run.label: base.path for base in bases for run in base.runs + base.excluded}
    for index, entry in enumerate(extending.algorithms):
        if entry.display in owners:
            raise ReachbenchError(
                f"{path}: algorithms[{index}]: label '{entry.display}' is a row of {owners[entry.display]}; give the "
                f"new row a label of its own (figures and claims select rows by label)"
            )


def _merged_profiles(bases: list[Suite]) -> dict[str, Profile]:
    profiles = dict(bases[0].file.profiles)
    for name, profile in profiles.items():
        exclude = [pattern for base in bases for pattern in base.file.profiles[name].exclude]
        profiles[name] = profile.model_copy(update={"exclude": exclude})
    return profiles


def _own_claims(path: Path, claims: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The file's claims in the extension family: Holm's correction then runs over them
    alone and leaves the extended suite's verdicts as its own report gives them."""
    own = []
    for index, claim in enumerate(claims):
        family = claim.get("family", EXTENSION_FAMILY)
        if family != EXTENSION_FAMILY:
            raise ReachbenchError(
                f"{path}: claims[{index}].family: an extending suite's claims form their own family, "
                f"'{EXTENSION_FAMILY}', so that Holm's correction leaves the extended suite's verdicts as they are "
                f"(got {family!r})"
            )
        own.append({**claim, "family": EXTENSION_FAMILY})
    return own


def _merged_file(path: Path, extending: ExtendingSuiteFile, bases: list[Suite]) -> tuple[SuiteFile, dict[str, str]]:
    """The suite file the extending suite expands as, and where each inherited entry was written."""
    origins: dict[str, str] = {}

    def gather(key: str, own: list[Any]) -> list[Any]:
        entries: list[Any] = []
        for base in bases:
            for index, entry in enumerate(getattr(base.file, key)):
                origins[f"{key}[{len(entries)}]"] = base.where(f"{key}[{index}]")
                entries.append(entry)
        for index, entry in enumerate(own):
            origins[f"{key}[{len(entries)}]"] = f"{path}: {key}[{index}]"
            entries.append(entry)
        return entries

    profiles = _merged_profiles(bases)
    for name in profiles:
        offset = 0
        for base in bases:
            for index in range(len(base.file.profiles[name].exclude)):
                origins[f"profiles.{name}.exclude[{offset}]"] = base.where(f"profiles.{name}.exclude[{index}]")
                offset += 1
    first = bases[0].file
    merged = SuiteFile(
        name=extending.name,
        description=extending.description,
        algorithms=gather("algorithms", extending.algorithms),
        env=first.env,
        seeds=first.seeds,
        budget=first.budget,
        evaluation=first.evaluation,
        exclude=gather("exclude", extending.exclude),
        include=gather("include", []),
        profiles=profiles,
        figures=extending.figures,
        claims=_own_claims(path, extending.claims),
    )
    return merged, origins


def _check_extended_runs_kept(path: Path, suite: Suite, bases: list[Suite]) -> None:
    """Every run of an extended suite is a run of this one, with its id: its logs are reused."""
    ids = {run.run_id for run in suite.runs}
    for base in bases:
        for run in base.runs:
            if run.run_id not in ids:
                raise ReachbenchError(
                    f"{path}: the run {run.title} ({run.config.label()}, id {run.run_id}) of {base.path} is not a run "
                    f"of this suite: an exclude of this file or of another extended suite drops it; an extending suite "
                    f"keeps every run of the suites it extends"
                )
