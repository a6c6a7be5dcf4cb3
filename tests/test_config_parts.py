"""Config parts: nested for the code, flat for suite files, studies and run ids."""

from __future__ import annotations

import pytest
from pydantic import Field

from reachbench.algorithms.mbmf import MBMFConfig
from reachbench.algorithms.mbmf_mppi import MBMFMPPIConfig
from reachbench.core.algorithm import AlgorithmConfig, ConfigPart
from reachbench.core.config import canonical_json
from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import validate


class _Part(ConfigPart):
    size: int = Field(default=3, gt=0, alias="part_size")
    name: str = "a"


class _Config(AlgorithmConfig):
    part: _Part = _Part()
    other: float = 1.0


class _Child(_Config):
    part: _Part = _Part(size=5)


def test_flat_params_go_into_their_part_and_come_out_flat():
    config = _Config.model_validate({"part_size": 7, "other": 2.0})
    assert config.part == _Part(size=7) and config.part.name == "a"
    assert config.model_dump() == {"part_size": 7, "name": "a", "other": 2.0}
    assert _Config.model_validate(config.model_dump()) == config
    assert list(_Config.flat_fields()) == ["part_size", "name", "other"]


def test_a_subclass_default_of_a_part_holds_for_the_keys_not_given():
    assert _Child().part.size == 5 and _Child.flat_fields()["part_size"].default == 5
    assert _Child.model_validate({"name": "b"}).part == _Part(size=5, name="b")


def test_errors_name_the_flat_key_and_the_flat_keys_allowed():
    with pytest.raises(ReachbenchError, match=r"key 'part_size': Input should be greater than 0"):
        validate(_Config, {"part_size": 0}, "params")
    with pytest.raises(ReachbenchError, match=r"unknown key 'size' \(allowed: part_size, name, other\)"):
        validate(_Config, {"size": 4}, "params")


def test_two_fields_with_one_flat_name_are_refused_when_the_class_is_defined():
    with pytest.raises(TypeError, match="part_size"):

        class _Clash(AlgorithmConfig):
            part: _Part = _Part()
            part_size: int = 1


def test_alg2_and_alg3_dump_the_flat_params_of_before():
    """The flat names and values the run ids of the reference were computed from."""
    alg2 = MBMFConfig().model_dump(mode="json")
    assert len(alg2) == 33 and alg2["model_hidden"] == [200, 200] and alg2["plan_horizon"] == 10 and alg2["her"] is False
    assert canonical_json(alg2) == canonical_json(MBMFConfig.model_validate(alg2).model_dump(mode="json"))
    alg3 = MBMFMPPIConfig.model_validate({"samples": 64, "model_steps": 100})
    assert (alg3.mppi.samples, alg3.model.steps, alg3.td3.her) == (64, 100, True)
    assert len(alg3.model_dump()) == 38 and "device" not in alg3.model_dump()
