"""The contract between the harness and an algorithm.

The harness gives an algorithm: the real env (already wrapped by the harness's
real-step recorder, which counts steps, records episodes and runs evaluations), its
validated config, the run's seed and a training log. The algorithm gives back a training
loop (`train`) and a deterministic, batched policy (`predict`) that the harness evaluates.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, SerializationInfo, SerializerFunctionWrapHandler, model_serializer, model_validator
from pydantic.fields import FieldInfo

# `Observation` is re-exported: plugins import it from here.
from reachbench.core.contract import AlgorithmLog, Observation, RealEnv

__all__ = ["Algorithm", "AlgorithmConfig", "ConfigPart", "Observation"]


class ConfigPart(BaseModel):
    """A group of an algorithm's params that its config nests for the code (`config.model.hidden`),
    while suite files, studies, `reachbench algorithms` and run ids see them flat, each
    under its alias where it has one (`model_hidden`), else under its name."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @classmethod
    def flat_name(cls, name: str) -> str:
        return cls.model_fields[name].alias or name


class AlgorithmConfig(BaseModel):
    """Base of every algorithm's typed config: unknown keys are errors, values are frozen.

    A run id hashes the config's full dump, so a field added to a config that already has
    logged runs would change every one of their ids. Such a field is named in `added_fields`
    of the class that declares it: at its default it is left out of the dump (the run is
    the one of before the field existed); at any other value it is part of the run.

    A field whose type is a `ConfigPart` groups params for the code; its fields are read and
    dumped flat, beside the others (`flat_fields`), so nesting them changes no run id.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: This class's own added fields; those of its base classes are added to them.
    added_fields: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        for name in cls.__dict__.get("added_fields", ()):
            field = cls.model_fields.get(name)
            if field is None or field.is_required():
                raise TypeError(f"{cls.__name__}.added_fields: '{name}' is not a field with a default")
        flat = [key for part in cls.parts().values() for key in map(part.flat_name, part.model_fields)]
        clashes = sorted({key for key in flat if flat.count(key) > 1 or key in cls.model_fields})
        if clashes:
            raise TypeError(f"{cls.__name__}: flat param name(s) {', '.join(clashes)} given by two fields")

    @classmethod
    def parts(cls) -> dict[str, type[ConfigPart]]:
        """The nested parts, by field name."""
        return {
            name: field.annotation
            for name, field in cls.model_fields.items()
            if isinstance(field.annotation, type) and issubclass(field.annotation, ConfigPart)
        }

    @classmethod
    def flat_fields(cls) -> dict[str, FieldInfo]:
        """Every param as a suite file writes it: a part's fields in its place, under their
        flat names, each with the default this config gives it."""
        fields: dict[str, FieldInfo] = {}
        parts = cls.parts()
        for name, field in cls.model_fields.items():
            if name not in parts:
                fields[name] = field
                continue
            default = field.get_default(call_default_factory=True)
            for part_name, part_field in parts[name].model_fields.items():
                flat = FieldInfo.merge_field_infos(part_field, default=getattr(default, part_name))
                fields[parts[name].flat_name(part_name)] = flat
        return fields

    @model_validator(mode="before")
    @classmethod
    def _nest_parts(cls, data: Any) -> Any:
        """Flat params (a suite file's) into the parts they belong to."""
        parts = cls.parts()
        if not parts or not isinstance(data, dict):
            return data
        data = dict(data)
        for name, part in parts.items():
            if name in data:  # given nested, by code
                continue
            flat_names = {part.flat_name(key) for key in part.model_fields}
            given = {key: data.pop(key) for key in list(data) if key in flat_names}
            if given:
                default = cls.model_fields[name].get_default(call_default_factory=True)
                data[name] = {**default.model_dump(by_alias=True), **given}
        return data

    @classmethod
    def flat_key(cls, loc: tuple[Any, ...]) -> tuple[Any, ...]:
        """The key a validation error names, as a suite file writes it: ('model', 'model_hidden')
        is 'model_hidden'."""
        if len(loc) > 1 and loc[0] in cls.parts():
            return loc[1:]
        return loc

    @classmethod
    def omitted_at_default(cls) -> dict[str, Any]:
        """Every added field of this class and its bases, with the default it is omitted at:
        the one of the class that added it (a subclass with another default dumps its own,
        since the runs of before the field had the old value)."""
        omitted: dict[str, Any] = {}
        for klass in reversed(cls.__mro__):
            for name in klass.__dict__.get("added_fields", ()):
                omitted.setdefault(name, klass.model_fields[name].get_default(call_default_factory=True))
        return dict(sorted(omitted.items()))

    @model_serializer(mode="wrap")
    def _flat_dump(self, handler: SerializerFunctionWrapHandler, info: SerializationInfo) -> Any:
        data = handler(self)
        if isinstance(data, dict):
            for name, default in self.omitted_at_default().items():
                if getattr(self, name) == default:
                    data.pop(name, None)
            for name in self.parts():
                if name in data:
                    data.pop(name)
                    data.update(getattr(self, name).model_dump(mode=info.mode, by_alias=True))
        return data


class Algorithm(ABC):
    """Base class of every algorithm, built-in or plugin.

    Subclasses set `Config` to their `AlgorithmConfig` subclass and implement `train`
    and `predict`. Registration is through the `reachbench.algorithms` entry-point group.

    :param config: the validated config, an instance of `Config`
    :param env: the real env; every step through it is counted as a real step
    :param seed: the run's seed; the harness has already seeded numpy, torch and the env
    :param log: where training losses and other per-update records go
    """

    Config: ClassVar[type[AlgorithmConfig]] = AlgorithmConfig
    #: Label of the actor whose episodes the recorder logs unless the algorithm says otherwise.
    default_actor: ClassVar[str] = "policy"
    #: Set by the harness; called by `safe_point`.
    _safe_point_hook: Callable[[], None] | None = None

    def __init__(self, config: Any, env: RealEnv, seed: int, log: AlgorithmLog) -> None:
        self.config = config
        self.env = env
        self.seed = seed
        self.log = log

    @abstractmethod
    def train(self, total_steps: int) -> None:
        """Interact with `self.env` for `total_steps` real steps, learning as it goes.

        The recorder raises `BudgetExhausted` on any step past the budget; the harness
        treats that as the normal end of training.
        """

    @abstractmethod
    def predict(self, observation: Observation) -> np.ndarray:
        """Deterministic actions for a batch: each value of `observation` has a leading
        batch axis; returns an array of shape (batch, action_dim)."""

    # ---- snapshots (optional) -------------------------------------------------------
    # An algorithm that implements these three lets an interrupted run resume; one that
    # does not (the default) still runs, and an interrupted run of it starts from zero.

    def state_dict(self) -> dict[str, Any] | None:
        """Everything the rest of `train` depends on (networks, optimisers, buffers, the
        generators it owns, where its loop is), as plain data for `torch.save`, or None
        (the default): this algorithm cannot be snapshot. Called only from `safe_point`.
        The harness saves the global generators (random, numpy, torch) and the envs itself."""
        return None

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Take back a `state_dict()` into a freshly built algorithm of the same config; the
        next `train(total_steps)` then goes on from the `safe_point` where it was taken."""
        raise NotImplementedError(f"{type(self).__name__} takes no snapshot")

    def safe_point(self) -> None:
        """Called by `train` where `state_dict()` holds all it depends on (built-in loops:
        at the start of each episode); the harness may write a snapshot here."""
        if self._safe_point_hook is not None:
            self._safe_point_hook()
