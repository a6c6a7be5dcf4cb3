"""A run's full config and its id: one run is a pure function of this."""

from __future__ import annotations

import hashlib
import json
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from reachbench.core.algorithm_registry import load_algorithm
from reachbench.core.devices import DeviceConfig, check_device
from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import validate
from reachbench.envs import EnvSpec

# Bumped when the protocol changes what a run measures, so old logs are not reused.
PROTOCOL_VERSION = 1


class Budget(BaseModel):
    """How much real experience a run may collect: real steps, episodes, or both
    (whichever is reached first)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    steps: int | None = Field(default=None, gt=0, description="real env steps")
    episodes: int | None = Field(default=None, gt=0, description="real episodes (the paper's x axis)")

    @model_validator(mode="after")
    def _at_least_one(self) -> Budget:
        if self.steps is None and self.episodes is None:
            raise ValueError("give steps, episodes or both")
        return self

    def max_steps(self, horizon: int) -> int:
        """An upper bound on real steps; episodes never exceed `horizon` steps."""
        by_episodes = self.episodes * horizon if self.episodes is not None else None
        return min(v for v in (self.steps, by_episodes) if v is not None)


class EvalProtocol(BaseModel):
    """Deterministic evaluation on a fixed, seeded set of goals at fixed real-step marks."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    every: int = Field(default=500, ge=0, description="real steps between evaluations; 0: only at start and end")
    episodes: int = Field(default=20, gt=0, description="evaluation goals (one episode each)")


def canonical_json(values: dict[str, Any]) -> str:
    """A config's JSON values in the one form its run id is computed from."""
    return json.dumps(values, sort_keys=True, separators=(",", ":"))


def run_id_of(config_json: str) -> str:
    """The run id of a config in canonical JSON (what a run log records as its config)."""
    return hashlib.sha256(config_json.encode()).hexdigest()[:16]


class RunConfig(BaseModel):
    """Everything that determines a run's results."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    algorithm: str
    params: dict[str, Any]
    env: EnvSpec
    seed: int = Field(ge=0)
    budget: Budget
    evaluation: EvalProtocol = EvalProtocol()
    protocol_version: int = PROTOCOL_VERSION

    def canonical_json(self) -> str:
        return canonical_json(self.model_dump(mode="json"))

    @property
    def run_id(self) -> str:
        return run_id_of(self.canonical_json())

    def label(self) -> str:
        return f"{self.algorithm} {self.env.label()} seed={self.seed}"


def resolve_run_config(
    algorithm: str,
    params: dict[str, Any] | None,
    env: dict[str, Any] | EnvSpec | None,
    seed: int,
    budget: dict[str, Any] | Budget,
    evaluation: dict[str, Any] | EvalProtocol | None = None,
    where: str = "run",
) -> RunConfig:
    """Validate every part and fill in defaults, so equal runs get equal ids.

    `params` are checked against the algorithm's own config; the stored params are the
    full, defaulted config, so omitting a default and spelling it out are the same run.
    """
    try:
        algo_cls = load_algorithm(algorithm)
    except ReachbenchError as error:
        raise type(error)(f"{where}: {error}") from None
    algo_config = validate(algo_cls.Config, params, f"{where}: algorithm '{algorithm}' params")
    if isinstance(algo_config, DeviceConfig):
        # Checked here, where every run's params enter, rather than deep inside the run;
        # not in the field's validator, so logs of GPU runs still load on a CPU machine.
        check_device(algo_config.device, f"{where}: algorithm '{algorithm}' params.device")
    env_spec = env if isinstance(env, EnvSpec) else validate(EnvSpec, env, f"{where}: env")
    budget_obj = budget if isinstance(budget, Budget) else validate(Budget, budget, f"{where}: budget")
    if evaluation is None:
        eval_obj = EvalProtocol()
    elif isinstance(evaluation, EvalProtocol):
        eval_obj = evaluation
    else:
        eval_obj = validate(EvalProtocol, evaluation, f"{where}: evaluation")
    if seed < 0:
        raise ReachbenchError(f"{where}: seed must be >= 0 (got {seed})")
    return RunConfig(
        algorithm=algorithm,
        params=algo_config.model_dump(mode="json"),
        env=env_spec,
        seed=seed,
        budget=budget_obj,
        evaluation=eval_obj,
    )
