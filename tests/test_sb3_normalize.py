"""SB3's `normalize` param: `false` is every SB3 run of before, bit for bit; `true` wraps the
env in VecNormalize, whose statistics train, evaluate and are saved with the policy."""

import json
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from pydantic import Field

import reachbench.execution.single_run as run_module
from reachbench.algorithms.sb3_offpolicy import DDPG, TD3, OffPolicyConfig
from reachbench.core.algorithm import AlgorithmConfig
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.core.protocol import Evaluator, RealStepRecorder
from reachbench.envs import make_env
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run

REPO = Path(__file__).resolve().parents[1]
BEFORE = json.loads((REPO / "tests/data/default_params_before_device.json").read_text())
#: `suites/baselines.yaml`'s setting.
BASELINES = {
    "env": {"reward": "sparse", "goal": "random", "horizon": 50},
    "budget": {"steps": 10000},
    "evaluation": {"every": 500, "episodes": 20},
}
#: Run ids computed by the code before `normalize` existed.
IDS_BEFORE = [
    ("td3", {}, 0, "03ee83c5663e1d43"),
    ("td3", {"her": True}, 0, "940bcc55606aef11"),
    ("td3", {"her": True}, 2, "2116beb671034992"),
    ("ddpg", {}, 0, "c38b388aa67f234f"),
    ("ddpg", {"her": True}, 1, "2971c247022d55ef"),
    ("td3", {"her": True, "action_noise": 0.2, "learning_starts": 1000}, 2, "1299dc7c2faf75a1"),
]
SMALL = {"learning_starts": 100, "net_arch": [32, 32], "batch_size": 64}
#: Short runs and what the code before `normalize` logged for them (on this project's
#: reference CPU: a seeded run repeats bit for bit only on the same kind of CPU).
LOGS_BEFORE = [
    pytest.param(
        "td3",
        {"her": True, **SMALL},
        {"horizon": 50},
        600,
        {"every": 200, "episodes": 5},
        "f1952c841dbd348d",
        {
            "return": [-50.0] * 12,
            "success": [False] * 12,
            "final_distance": [
                0.4468824565410614,
                0.35177087783813477,
                0.30285972356796265,
                0.40713757276535034,
                0.3836733400821686,
                0.7688797116279602,
                0.6098947525024414,
                0.7627639174461365,
                0.7346739172935486,
                0.7461061477661133,
                0.570125162601471,
                0.42218276858329773,
            ],
            "evaluations": [
                [0.0, 0.2, -48.8, 0.14050762852966062],
                [200.0, 0.0, -50.0, 0.4244176580775475],
                [400.0, 0.0, -50.0, 0.728010124236706],
                [600.0, 0.0, -50.0, 0.3107844839820008],
            ],
            "last_losses": {"critic_loss": 0.3588622808456421, "actor_loss": 6.877078056335449},
        },
        id="td3-her",
    ),
    pytest.param(
        "ddpg",
        SMALL,
        {"horizon": 25},
        300,
        {"every": 150, "episodes": 5},
        "c0513cb91161f98a",
        {
            "return": [-25.0, -25.0, -20.0, -25.0, -25.0, -25.0, -25.0, -25.0, -25.0, -25.0, -23.0, -25.0],
            "success": [False] * 12,
            "final_distance": [
                0.3824363350868225,
                0.25723105669021606,
                0.09912770986557007,
                0.1807502657175064,
                0.24882039427757263,
                0.5401716232299805,
                0.7251811623573303,
                0.5409374833106995,
                0.5273256301879883,
                0.47447293996810913,
                0.14680834114551544,
                0.22281131148338318,
            ],
            "evaluations": [
                [0.0, 0.0, -25.0, 0.12472848059639419],
                [150.0, 0.0, -24.8, 0.5913660498863711],
                [300.0, 0.0, -25.0, 0.3708087233532963],
            ],
            "last_losses": {"actor_loss": 6.6779561042785645, "critic_loss": 0.030280277132987976},
        },
        id="ddpg",
    ),
]
EVAL_KEYS = ["step", "success_rate", "mean_return", "mean_final_distance"]


# ---- normalize: false is the run of before ----------------------------------------------------
@pytest.mark.parametrize("name", ["ddpg", "td3"])
@pytest.mark.parametrize("her", [False, True])
def test_normalize_false_dumps_as_before_it_existed(name, her):
    config_cls = {"ddpg": DDPG, "td3": TD3}[name].Config
    expected = {**BEFORE[name], "her": her}
    assert config_cls(her=her).model_dump(mode="json") == expected
    assert config_cls(her=her, normalize=False).model_dump(mode="json") == expected
    assert config_cls(her=her, normalize=True).model_dump(mode="json") == {**expected, "normalize": True}


@pytest.mark.parametrize(("name", "params", "seed", "run_id"), IDS_BEFORE)
def test_normalize_false_keeps_the_run_ids_of_before(name, params, seed, run_id):
    def resolved(extra):
        return resolve_run_config(name, {**params, **extra}, BASELINES["env"], seed, BASELINES["budget"], BASELINES["evaluation"])

    assert resolved({}).run_id == run_id
    assert resolved({"normalize": False}).run_id == run_id
    normalized = resolved({"normalize": True})
    assert normalized.run_id != run_id and normalized.params["normalize"] is True


@pytest.mark.slow
@pytest.mark.parametrize(("name", "params", "env", "steps", "evaluation", "run_id", "before"), LOGS_BEFORE)
def test_normalize_false_logs_the_run_of_before(results_dir, name, params, env, steps, evaluation, run_id, before):
    config = resolve_run_config(name, {**params, "normalize": False}, env, 0, {"steps": steps}, evaluation)
    assert config.run_id == run_id
    log = read_run(execute_run(config, results_dir))
    assert log.episodes["return"].tolist() == before["return"]
    assert log.episodes.success.tolist() == before["success"]
    assert log.episodes.final_distance.tolist() == before["final_distance"]
    assert log.evaluations[EVAL_KEYS].values.tolist() == before["evaluations"]
    last = log.losses.iloc[-1]
    assert {key: last[key] for key in before["last_losses"]} == before["last_losses"]


def test_added_fields_are_collected_from_every_base_and_checked():
    assert OffPolicyConfig.omitted_at_default() == {"device": "cpu", "normalize": False}
    assert TD3.Config.omitted_at_default() == {"device": "cpu", "normalize": False}
    assert AlgorithmConfig.omitted_at_default() == {}
    with pytest.raises(TypeError, match=r"Broken.added_fields: 'nope' is not a field with a default"):
        type(
            "Broken",
            (AlgorithmConfig,),
            {"added_fields": ("nope",), "__annotations__": {"added_fields": ClassVar[tuple[str, ...]]}},
        )

    class Later(OffPolicyConfig):
        added_fields: ClassVar[tuple[str, ...]] = ("clip",)
        clip: float = Field(default=10.0)

    assert Later().model_dump(mode="json") == BEFORE["ddpg"]
    assert Later(clip=5.0, device="auto").model_dump(mode="json") == {**BEFORE["ddpg"], "clip": 5.0, "device": "auto"}

    class NormalizedByDefault(OffPolicyConfig):
        normalize: bool = True

    assert NormalizedByDefault().model_dump(mode="json") == {**BEFORE["ddpg"], "normalize": True}
    assert NormalizedByDefault(normalize=False).model_dump(mode="json") == BEFORE["ddpg"]


# ---- normalize: true ----------------------------------------------------------------------
NORMALIZED = {"her": True, "normalize": True, **SMALL}
STEPS = 300


@pytest.fixture(scope="module")
def normalized_run(tmp_path_factory):
    """A short TD3 + HER run with `normalize: true`, its log, and its policy saved at the
    moment of the last evaluation (SB3 updates once more after the last step)."""
    saved = tmp_path_factory.mktemp("saved")
    instances: list[TD3] = []

    class Captured(TD3):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            instances.append(self)

    def save_at_the_end(evaluations):
        if evaluations[-1].step == STEPS:
            instances[0].save(saved)

    config = resolve_run_config("td3", NORMALIZED, {"horizon": 25}, 0, {"steps": STEPS}, {"every": 150, "episodes": 5})
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(run_module, "load_algorithm", lambda name: Captured)
        log = read_run(execute_run(config, tmp_path_factory.mktemp("results"), on_evaluation=save_at_the_end))
    return config, log, instances[0], saved


def _fresh(config, cls=TD3) -> TD3:
    recorder = RealStepRecorder(make_env(config.env), 10, lambda episode: None)
    recorder.reset(seed=config.seed)
    return cls(cls.Config.model_validate(config.params), recorder, config.seed, None)


def _stats(algo: TD3) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    return {key: (rms.mean.copy(), rms.var.copy(), rms.count) for key, rms in algo.normalizer.obs_rms.items()}


@pytest.mark.slow
def test_a_saved_policy_evaluates_as_the_run_did(normalized_run):
    config, log, _, saved = normalized_run
    last = log.evaluations.iloc[-1]
    assert last.step == STEPS
    fresh = _fresh(config)
    fresh.load(saved)
    result = Evaluator(config.env, config.evaluation.episodes, config.seed).evaluate(fresh.predict, STEPS, 0)
    assert (result.success_rate, result.mean_return, result.mean_final_distance) == (
        last.success_rate,
        last.mean_return,
        last.mean_final_distance,
    )
    # The statistics are what makes it so: the same networks on fresh statistics act otherwise.
    untrained_stats = _fresh(config)
    untrained_stats.model.set_parameters(str(saved / "model.zip"))
    obs = {key: np.stack([np.asarray(value)] * 2) for key, value in make_env(config.env).reset(seed=0)[0].items()}
    assert not np.array_equal(untrained_stats.predict(obs), fresh.predict(obs))


@pytest.mark.slow
def test_the_statistics_move_in_training_and_stay_in_evaluation(normalized_run):
    config, _, algo, _ = normalized_run
    stats = _stats(algo)
    assert set(stats) == {"observation", "achieved_goal", "desired_goal"}
    for key, (mean, var, count) in stats.items():
        assert count > STEPS, key  # every step and reset of the run
        assert not np.allclose(mean, 0.0) and not np.allclose(var, 1.0), key
    Evaluator(config.env, config.evaluation.episodes, config.seed).evaluate(algo.predict, STEPS, 0)
    after = _stats(algo)
    for key, (mean, var, count) in stats.items():
        np.testing.assert_array_equal(after[key][0], mean)
        np.testing.assert_array_equal(after[key][1], var)
        assert after[key][2] == count


def test_the_buffer_keeps_original_observations_and_her_rewards_use_original_goals(normalized_run):
    _, log, algo, _ = normalized_run
    buffer, normalizer = algo.model.replay_buffer, algo.normalizer
    first = np.asarray(log.episodes.grip[0])  # the first episode's grip as stepped (the log keeps 0.01 mm)
    np.testing.assert_allclose(buffer.observations["achieved_goal"][: len(first) - 1, 0], first[:-1], rtol=0, atol=1e-5)
    np.random.seed(0)
    raw = buffer.sample(256, env=None)
    np.random.seed(0)
    normalized = buffer.sample(256, env=normalizer)
    assert raw.rewards.unique().tolist() == [-1.0, 0.0]  # relabelled goals reached and not
    assert normalized.rewards.equal(raw.rewards)
    for key in ("observation", "achieved_goal", "desired_goal"):
        expected = normalizer.normalize_obs({k: v.numpy() for k, v in raw.observations.items()})[key]
        np.testing.assert_array_equal(normalized.observations[key].numpy(), expected)


def test_loading_a_policy_saved_with_other_normalize_is_refused(normalized_run, tmp_path):
    config, _, algo, saved = normalized_run
    plain = resolve_run_config("td3", {**NORMALIZED, "normalize": False}, config.env, 0, {"steps": STEPS})
    with pytest.raises(ReachbenchError, match=r"params.normalize is False, but vecnormalize.pkl is there"):
        _fresh(plain).load(saved)
    _fresh(plain).save(tmp_path / "plain")
    assert sorted(p.name for p in (tmp_path / "plain").iterdir()) == ["model.zip"]
    with pytest.raises(ReachbenchError, match=r"params.normalize is True, but vecnormalize.pkl is missing"):
        algo.load(tmp_path / "plain")
