"""Study files (`suites/tune/*.yaml`): the base run, the search space, the objective, the
seeds each trial is scored on, the sampler and the pruner. Validated before any trial."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from reachbench.core.algorithm_registry import load_algorithm
from reachbench.core.config import Budget, EvalProtocol, RunConfig, resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import check_utf8_text
from reachbench.core.validation import read_yaml, validate
from reachbench.envs import EnvSpec
from reachbench.reports.metrics import MetricSpec


class BaseRun(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    algorithm: str
    params: dict[str, Any] = {}
    env: dict[str, Any] = {}
    budget: Budget
    evaluation: EvalProtocol = EvalProtocol()


class ParamSpace(BaseModel):
    """One searched param: `float`/`int` in [low, high] (optionally log-scaled), or
    `categorical` over `choices`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    type: Literal["float", "int", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = Field(default=None, gt=0)
    choices: list[Any] | None = None

    @model_validator(mode="after")
    def _well_formed(self) -> ParamSpace:
        if self.type == "categorical":
            if not self.choices:
                raise ValueError("categorical needs a non-empty list of choices")
            if self.low is not None or self.high is not None or self.log:
                raise ValueError("categorical takes only choices (no low, high or log)")
            return self
        if self.low is None or self.high is None:
            raise ValueError(f"{self.type} needs low and high")
        if self.choices is not None:
            raise ValueError(f"{self.type} takes low and high, not choices")
        if not self.low < self.high:
            raise ValueError(f"empty range: low ({self.low:g}) must be below high ({self.high:g})")
        if self.log and self.low <= 0:
            raise ValueError(f"log scale needs a positive low bound (got {self.low:g})")
        if self.log and self.step is not None:
            raise ValueError("log scale and step cannot be combined")
        if self.type == "int":
            for name, value in (("low", self.low), ("high", self.high), ("step", self.step)):
                if value is not None and value != int(value):
                    raise ValueError(f"int needs whole numbers; {name} is {value:g}")
        return self

    def probes(self) -> list[Any]:
        """Values the search can reach at its edges (every choice): each must make a valid run."""
        if self.choices is not None:
            return list(self.choices)
        assert self.low is not None and self.high is not None
        high = self.high
        if self.step is not None:  # optuna's grid ends at the last step below high
            high = self.low + math.floor((self.high - self.low) / self.step + 1e-9) * self.step
        return [int(self.low), int(high)] if self.type == "int" else [self.low, high]


class SamplerSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    type: Literal["tpe", "random"] = "tpe"
    seed: int = 0
    n_startup_trials: int = Field(default=5, ge=0, description="tpe: random trials before modelling")


class PrunerSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    type: Literal["median", "none"] = "median"
    n_startup_trials: int = Field(default=3, ge=0, description="trials that are never pruned")
    warmup_marks: int = Field(
        default=1,
        ge=0,
        description="evaluation marks (optuna steps) at the start of the first seed that are never pruned at",
    )


class StudyFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    base: BaseRun
    search: dict[str, ParamSpace] = Field(min_length=1)
    objective: MetricSpec
    seeds: list[int] = Field(min_length=1)
    sampler: SamplerSpec = SamplerSpec()
    pruner: PrunerSpec = PrunerSpec()
    enqueue: list[dict[str, Any]] = Field(default=[], description="param sets tried first (e.g. the defaults)")

    @model_validator(mode="before")
    @classmethod
    def _metric_by_name(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("objective"), str):
            return {**data, "objective": {"name": data["objective"]}}
        return data

    @model_validator(mode="after")
    def _objective_of_one_run(self) -> StudyFile:
        if not self.objective.per_run:
            raise ValueError(
                f"objective {self.objective.name} needs a sweep of runs; a trial scores each seed's run on its own (use a per-run metric such as steps_to_success)"
            )
        return self


class Study(BaseModel):
    model_config = ConfigDict(frozen=True)

    path: Path
    file: StudyFile

    @property
    def name(self) -> str:
        return self.file.name

    def run_config(self, params: dict[str, Any], seed: int) -> RunConfig:
        base = self.file.base
        return resolve_run_config(
            base.algorithm,
            {**base.params, **params},
            base.env,
            seed,
            base.budget,
            base.evaluation,
            where=f"{self.path}: trial",
        )


def encode_choice(value: Any) -> Any:
    """Optuna's categorical choices must be primitives; lists (net_arch, say) go as JSON."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def decode_choice(space: ParamSpace, value: Any) -> Any:
    if space.choices is not None and any(isinstance(c, (list, dict)) for c in space.choices):
        return json.loads(value) if isinstance(value, str) else value
    return value


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every check happens here, before any trial."""
    path = Path(path)
    check_utf8_text(path, "study file")
    study_file = validate(StudyFile, read_yaml(path, "study file"), str(path))
    study = Study(path=path, file=study_file)
    base = study_file.base
    try:
        fields = load_algorithm(base.algorithm).Config.flat_fields()
    except ReachbenchError as error:
        raise ReachbenchError(f"{path}: base.algorithm: {error}") from None
    for key in study_file.search:
        if key not in fields:
            raise ReachbenchError(
                f"{path}: search.{key}: '{key}' is not a param of algorithm '{base.algorithm}' (allowed: {', '.join(fields)})"
            )
    validate(EnvSpec, base.env, f"{path}: base.env")
    # Every value a trial can get (the range's ends, every choice, every enqueued set) must
    # make a valid run: a bad one would only show as failed trials, each using up a trial.
    first = {key: space.probes()[0] for key, space in study_file.search.items()}
    for key, space in study_file.search.items():
        for value in space.probes():
            _check_params(study, {**first, key: value}, f"search.{key}: value {value!r}")
    for i, params in enumerate(study_file.enqueue):
        unknown = sorted(set(params) - set(study_file.search))
        if unknown:
            raise ReachbenchError(
                f"{path}: enqueue[{i}]: {', '.join(unknown)} not in search (searched: {', '.join(study_file.search)})"
            )
        _check_params(study, {**first, **params}, f"enqueue[{i}]")
    return study


def _check_params(study: Study, params: dict[str, Any], where: str) -> None:
    try:
        study.run_config(params, study.file.seeds[0])
    except ReachbenchError as error:
        detail = str(error).removeprefix(f"{study.path}: trial").lstrip(": ")
        raise ReachbenchError(f"{study.path}: {where}: {detail}") from None
