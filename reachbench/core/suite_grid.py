"""A suite file's schema and the grid of runs it expands to: declarative YAML that crosses
algorithms x env specs x seeds x params.

A suite expands to a list of `RunConfig`s; everything is validated before any run starts,
with errors that name the file, the key path and what is allowed. `reachbench.core.suite.load_suite`
reads these and the suite files that extend others (`reachbench.core.suite_extends`).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator

from reachbench.core.algorithm_registry import PluginError
from reachbench.core.config import Budget, EvalProtocol, RunConfig, resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import read_yaml, validate
from reachbench.envs import EnvSpec

Scalar = str | int | float | bool
SELECTABLE = "algorithm, label, seed, env.<field>, params.<param>"


def _non_empty_axes(axes: dict[str, Any]) -> dict[str, Any]:
    for key, value in axes.items():
        if isinstance(value, list) and not value:
            raise ValueError(f"axis '{key}' is empty (give at least one value)")
    return axes


class AlgorithmEntry(BaseModel):
    """One algorithm of the suite: fixed params, and params crossed as axes."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    label: str | None = Field(default=None, description="name in figures and status (default: name)")
    params: dict[str, Any] = {}
    axes: dict[str, list[Any]] = Field(default={}, description="param -> values, crossed")

    _check_axes = field_validator("axes")(classmethod(lambda cls, v: _non_empty_axes(v)))

    @property
    def display(self) -> str:
        return self.label or self.name


class Profile(BaseModel):
    """Overrides for a named profile (`--profile quick|paper`)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    seeds: list[int] | None = Field(default=None, min_length=1)
    budget: Budget | None = None
    evaluation: EvalProtocol | None = None
    env: dict[str, Scalar | list[Scalar]] | None = None
    params: dict[str, Any] | None = Field(
        default=None, description="algorithm params set on every entry whose algorithm has them (e.g. learning_starts)"
    )
    exclude: list[dict[str, Scalar]] = Field(
        default=[],
        description=(
            "drop, under this profile only, the grid's combinations matching all given keys (rows that no "
            "claim of the profile needs); figures and claims that select them show them as absent"
        ),
    )

    _check_env = field_validator("env")(classmethod(lambda cls, v: v if v is None else _non_empty_axes(v)))


class IncludeEntry(BaseModel):
    """A single extra combination added to the grid."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    algorithm: AlgorithmEntry
    env: dict[str, Scalar] = {}
    seed: int = Field(ge=0)


class SuiteFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    algorithms: list[AlgorithmEntry] = Field(min_length=1)
    env: dict[str, Scalar | list[Scalar]] = Field(default={}, description="env spec field -> value or list (an axis)")
    seeds: list[int] = Field(min_length=1)
    budget: Budget
    evaluation: EvalProtocol = EvalProtocol()
    exclude: list[dict[str, Scalar]] = Field(default=[], description="drop combinations matching all given keys")
    include: list[IncludeEntry] = []
    profiles: dict[str, Profile] = {}
    # Declared here, interpreted by the report (reachbench.reports); kept raw so the runner
    # does not depend on the report.
    figures: list[dict[str, Any]] = []
    claims: list[dict[str, Any]] = []

    _check_env = field_validator("env")(classmethod(lambda cls, v: _non_empty_axes(v)))

    @field_validator("seeds")
    @classmethod
    def _seeds_non_negative(cls, seeds: list[int]) -> list[int]:
        if any(s < 0 for s in seeds):
            raise ValueError("seeds must be >= 0")
        return seeds


class SuiteRun(BaseModel):
    """One expanded run with the labels that figures and status select on."""

    model_config = ConfigDict(frozen=True)

    label: str  # the algorithm entry's label: what selections match
    title: str  # label plus the axis values, for status lines
    config: RunConfig
    # Set when the algorithm is registered but its plugin is broken: the run is reported
    # failed with this reason instead of taking the whole suite down.
    broken: str | None = None

    @property
    def run_id(self) -> str:
        return self.config.run_id

    def selectors(self) -> dict[str, Any]:
        """Keys `exclude`, figures and claims match on: algorithm, label, seed, env.*, params.*."""
        values: dict[str, Any] = {
            "algorithm": self.config.algorithm,
            "label": self.label,
            "seed": self.config.seed,
        }
        values.update({f"env.{k}": v for k, v in self.config.env.model_dump().items()})
        values.update({f"params.{k}": v for k, v in self.config.params.items()})
        return values


class Suite(BaseModel):
    model_config = ConfigDict(frozen=True)

    path: Path
    file: SuiteFile
    profile: str | None
    runs: list[SuiteRun]
    #: Runs of the file's grid that the profile's `exclude` drops: selections may name them.
    excluded: list[SuiteRun] = []
    #: The suites this one extends (`reachbench.core.suite_extends`), each expanded on its own under
    #: the same profile; their figures and claims are this suite's too.
    extends: list[Suite] = []
    #: Where an entry of `file` was written, by key (`algorithms[3]`: `fig8.yaml: algorithms[3]`),
    #: for the entries an extending suite takes from other files; the others are `path`'s own.
    origins: dict[str, str] = {}

    @property
    def name(self) -> str:
        return self.file.name

    def where(self, key: str) -> str:
        """`<file>: <key>` for an entry of `file`, naming the file that wrote it."""
        return self.origins.get(key, f"{self.path}: {key}")


def matches(selectors: dict[str, Any], pattern: dict[str, Any]) -> bool:
    """Whether every key of `pattern` selects: equal to its value, or, for a value
    `{any: [...]}`, equal to one of those (a list value is itself a value: `net_arch: [64, 64]`)."""
    return all(key in selectors and _selects(selectors[key], value) for key, value in pattern.items())


def _selects(actual: Any, wanted: Any) -> bool:
    if isinstance(wanted, dict) and set(wanted) == {"any"} and isinstance(wanted["any"], list):
        return actual in wanted["any"]
    return bool(actual == wanted)


def _line_and_column(before: str) -> tuple[int, int]:
    """Line and column (1-based) of the character right after the text `before`."""
    return before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1


def check_utf8_text(path: str | Path, what: str) -> None:
    """Suite and study files are UTF-8 YAML text. Other bytes (a binary file, Latin-1 or
    UTF-16 text) are a one-line error naming the file and the first bad byte, instead of
    a UnicodeDecodeError traceback. An unreadable file is left to `read_yaml` to report."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ReachbenchError(f"{path}: UTF-16 text; save the {what} as UTF-8")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line, column = _line_and_column(data[: error.start].decode("latin-1"))  # columns count bytes
        byte = data[error.start]
        # Latin-1 decodes any bytes; text in it shows no control characters, binary data does.
        if b"\x00" in data or yaml.reader.Reader.NON_PRINTABLE.search(data.decode("latin-1")):
            raise ReachbenchError(
                f"{path}:{line}: not a text file: byte 0x{byte:02x} at column {column} is not UTF-8; "
                f"a {what} must be UTF-8 YAML text"
            ) from None
        as_latin1 = bytes([byte]).decode("latin-1")
        raise ReachbenchError(
            f"{path}:{line}: not UTF-8 text: byte 0x{byte:02x} at column {column} ({as_latin1!r} in Latin-1); "
            f"save the {what} as UTF-8"
        ) from None
    bad = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if bad is not None:
        line, column = _line_and_column(text[: bad.start()])
        raise ReachbenchError(
            f"{path}:{line}: not a text file: control character U+{ord(bad.group()):04X} at column {column}; "
            f"a {what} must be UTF-8 YAML text"
        )


def read_suite_data(path: Path) -> Any:
    """A suite file's parsed YAML, not yet validated."""
    check_utf8_text(path, "suite file")
    return read_yaml(path, "suite file")


def read_suite_file(path: Path) -> SuiteFile:
    return validate(SuiteFile, read_suite_data(path), str(path))


def _axes_product(axes: dict[str, Any]) -> list[dict[str, Any]]:
    """Lists are axes, scalars are fixed: {'a': [1, 2], 'b': 3} -> [{a:1,b:3}, {a:2,b:3}]."""
    keys = list(axes)
    values = [v if isinstance(v, list) else [v] for v in axes.values()]
    return [dict(zip(keys, combo)) for combo in itertools.product(*values)]


def _algorithm_fields(name: str) -> set[str] | None:
    """The config fields of algorithm `name`; None when it is unknown or its plugin is broken
    (reported where its runs are built)."""
    from reachbench.core.algorithm_registry import load_algorithm

    try:
        return set(load_algorithm(name).Config.flat_fields())
    except ReachbenchError:
        return None


def _params_it_has(algorithm: str, params: dict[str, Any]) -> dict[str, Any]:
    fields = _algorithm_fields(algorithm) or set()
    return {k: v for k, v in params.items() if k in fields}


def _check_profile_params(path: Path, profile: str | None, params: dict[str, Any], suite_file: SuiteFile) -> None:
    names = {entry.name for entry in suite_file.algorithms} | {extra.algorithm.name for extra in suite_file.include}
    fields = [_algorithm_fields(name) for name in names]
    if any(f is None for f in fields):
        return  # a broken plugin's params are unknown: its own runs fail, the others go on
    known = set().union(*fields)
    for key in params:
        if key not in known:
            raise ReachbenchError(
                f"{path}: profiles.{profile}.params: '{key}' is a param of none of the suite's algorithms "
                f"({', '.join(sorted(names))})"
            )


def expand_suite(
    path: Path, suite_file: SuiteFile, profile: str | None = None, origins: Mapping[str, str] | None = None
) -> Suite:
    """Expand a validated suite file. `origins` names the file and key of entries written
    elsewhere (an extending suite's), by their key in `suite_file`, for error messages."""
    origins = dict(origins or {})

    def where(key: str) -> str:
        return origins.get(key, f"{path}: {key}")

    seeds, budget, evaluation, env_axes = suite_file.seeds, suite_file.budget, suite_file.evaluation, dict(suite_file.env)
    if profile is not None:
        if profile not in suite_file.profiles:
            allowed = ", ".join(suite_file.profiles) or "none defined"
            raise ReachbenchError(f"{path}: profile '{profile}' does not exist (allowed: {allowed})")
        chosen = suite_file.profiles[profile]
        seeds = chosen.seeds or seeds
        budget = chosen.budget or budget
        evaluation = chosen.evaluation or evaluation
        env_axes.update(chosen.env or {})
    profile_params = suite_file.profiles[profile].params or {} if profile is not None else {}
    _check_profile_params(path, profile, profile_params, suite_file)

    runs: dict[str, SuiteRun] = {}
    grid_selectors: list[dict[str, Any]] = []
    excluded: list[SuiteRun] = []
    profile_exclude = suite_file.profiles[profile].exclude if profile is not None else []

    def add(entry: AlgorithmEntry, located: str, env: dict[str, Any], seed: int, axis_params: dict[str, Any], grid: bool) -> None:
        params = {**entry.params, **_params_it_has(entry.name, profile_params), **axis_params}
        env_spec = validate(EnvSpec, env, f"{path}: env")
        broken = None
        try:
            config = resolve_run_config(entry.name, params, env_spec, seed, budget, evaluation, where=located)
        except PluginError as error:
            # Its params cannot be checked without the plugin; the id uses them as given.
            broken = str(error)
            config = RunConfig(algorithm=entry.name, params=params, env=env_spec, seed=seed, budget=budget, evaluation=evaluation)
        suffix = "".join(f" {k}={v}" for k, v in axis_params.items())
        run = SuiteRun(label=entry.display, title=entry.display + suffix, config=config, broken=broken)
        if grid:
            grid_selectors.append(run.selectors())
        # `exclude` thins the grid; an explicit `include` always stands.
        if grid and any(matches(run.selectors(), pattern) for pattern in suite_file.exclude):
            return
        if grid and any(matches(run.selectors(), pattern) for pattern in profile_exclude):
            excluded.append(run)
            return
        existing = runs.setdefault(run.run_id, run)
        if existing.label != run.label:
            raise ReachbenchError(
                f"{located} (label '{run.label}') defines the same run as the entry labelled "
                f"'{existing.label}' ({config.label()}); a run has one label: drop one entry or make their params differ"
            )

    env_grid = _axes_product(env_axes)
    for index, entry in enumerate(suite_file.algorithms):
        for axis_params in _axes_product(entry.axes):
            for env, seed in itertools.product(env_grid, seeds):
                add(entry, where(f"algorithms[{index}]"), env, seed, axis_params, grid=True)
    # An included combination takes the suite's fixed (non-axis) env values unless it sets them.
    fixed_env = {k: v for k, v in env_axes.items() if not isinstance(v, list)}
    for index, extra in enumerate(suite_file.include):
        for axis_params in _axes_product(extra.algorithm.axes):
            add(
                extra.algorithm,
                where(f"include[{index}]") + ".algorithm",
                {**fixed_env, **extra.env},
                extra.seed,
                axis_params,
                grid=False,
            )
    for index, pattern in enumerate(suite_file.exclude):
        if any(matches(selectors, pattern) for selectors in grid_selectors):
            continue
        unknown = [key for key in pattern if not any(key in selectors for selectors in grid_selectors)]
        # A profile may narrow the grid (fewer seeds, one reward) below what an exclude
        # addresses; so under a profile only unknown keys are errors, the file's own grid
        # is where an exclude must match.
        if unknown:
            raise ReachbenchError(
                f"{where(f'exclude[{index}]')}: unknown key(s) {', '.join(unknown)} in {dict(pattern)} (selectable: {SELECTABLE})"
            )
        if profile is None:
            raise ReachbenchError(f"{where(f'exclude[{index}]')}: {dict(pattern)} matches no run of the grid")
    for index, pattern in enumerate(profile_exclude):
        if not any(matches(selectors, pattern) for selectors in grid_selectors):
            raise ReachbenchError(f"{where(f'profiles.{profile}.exclude[{index}]')}: {dict(pattern)} matches no run of the grid")
    return Suite(path=path, file=suite_file, profile=profile, runs=list(runs.values()), excluded=excluded, origins=origins)
