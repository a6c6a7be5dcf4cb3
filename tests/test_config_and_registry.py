import pytest

from reachbench.core.algorithm_registry import available_names, load_algorithm
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import ReachbenchError


def _config(**overrides):
    kwargs = dict(algorithm="td3", params={}, env={}, seed=0, budget={"steps": 100})
    kwargs.update(overrides)
    return resolve_run_config(**kwargs)


def test_builtins_register_through_entry_points():
    assert {"ddpg", "td3", "oracle", "random"} <= set(available_names())
    assert load_algorithm("td3").Config.model_fields["her"].default is False


def test_unknown_algorithm_lists_the_available_ones():
    with pytest.raises(ReachbenchError, match=r"unknown algorithm 'sac' \(available: .*ddpg.*td3"):
        load_algorithm("sac")


def test_run_id_is_a_hash_of_the_defaulted_config():
    base = _config()
    assert base.run_id == _config(params={"her": False}).run_id
    assert base.params["learning_rate"] == 1e-3
    assert base.run_id != _config(params={"her": True}).run_id
    assert base.run_id != _config(seed=1).run_id
    assert base.run_id != _config(env={"reward": "dense"}).run_id
    assert len(base.run_id) == 16


def test_unknown_and_ill_typed_params_name_the_key():
    with pytest.raises(ReachbenchError, match=r"unknown key 'hre' \(allowed: .*her.*\)"):
        _config(params={"hre": True})
    with pytest.raises(ReachbenchError, match=r"key 'batch_size'.*got 'big'"):
        _config(params={"batch_size": "big"})
    with pytest.raises(ReachbenchError, match=r"budget: key 'steps'"):
        _config(budget={"steps": -5})
