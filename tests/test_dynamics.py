import numpy as np
import pytest
import torch

from reachbench.components.models import DynamicsModel, ModelTrainer, ModelTrainingConfig, Normalizer, TransitionData
from reachbench.envs import EnvSpec, make_env


def _random_fetch_data(steps: int, seed: int = 0) -> TransitionData:
    env = make_env(EnvSpec(horizon=50))
    rng = np.random.default_rng(seed)
    data = TransitionData(10, 4, val_fraction=0.2, seed=seed)
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        action = rng.uniform(-1, 1, 4).astype(np.float32)
        nxt, _, terminated, truncated, _ = env.step(action)
        data.add(obs["observation"], action, nxt["observation"])
        obs = env.reset()[0] if terminated or truncated else nxt
    return data


@pytest.fixture(scope="module")
def fetch_data():
    return _random_fetch_data(400)


@pytest.fixture(autouse=True)
def one_thread():
    # As in every run (`execute_run`): more threads than free cores thrash on shared machines.
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.mark.slow
def test_model_beats_predicting_no_change_by_a_wide_margin(fetch_data):
    torch.manual_seed(0)
    model = DynamicsModel(10, 4, hidden=(200, 200))
    config = ModelTrainingConfig(steps=400, eval_every=100, patience=0, gate_threshold=0.1)
    result = ModelTrainer(model, config, seed=0).fit(fetch_data)
    assert result.steps == 400
    assert result.val_samples > 40 and result.samples + result.val_samples == 400
    # One-step error on held-out real transitions: well under a tenth of "no change".
    assert result.val_mse < 0.1 * result.no_change_mse
    assert result.relative_error == pytest.approx(result.val_mse / result.no_change_mse)
    assert result.accurate
    obs, act, nxt = fetch_data.split(validation=True)
    grip_error = np.linalg.norm(model.predict(obs, act)[:, :3] - nxt[:, :3], axis=1).mean()
    no_change = np.linalg.norm(obs[:, :3] - nxt[:, :3], axis=1).mean()
    assert grip_error < 0.3 * no_change
    # The training curve is recorded and goes down.
    assert len(result.curve) == 4 and result.curve[-1][1] < result.curve[0][1]


@pytest.mark.slow
def test_early_stopping_ends_a_fit_that_stops_improving_and_keeps_its_best_weights(fetch_data):
    # 400 random transitions overfit a 2x200 model within a few hundred steps: the validation
    # error turns up, so a fit with patience stops well before its cap of 2,000 steps.
    torch.manual_seed(0)
    model = DynamicsModel(10, 4, hidden=(200, 200))
    result = ModelTrainer(model, ModelTrainingConfig(steps=2000, eval_every=50, patience=2), seed=0).fit(fetch_data)
    errors = [val for _, _, val in result.curve]
    assert result.steps == result.curve[-1][0] < 2000
    # It ran `patience` checks past its best one, none of them 1% better than the best.
    best = int(np.argmin(errors))
    assert len(errors) - 1 - best == 2
    assert all(error >= errors[best] * 0.99 for error in errors[best + 1 :])
    # The model it keeps is the best one: its validation error is the curve's minimum.
    assert result.val_error == pytest.approx(min(errors))
    v_inputs, v_targets = ModelTrainer(model, ModelTrainingConfig(), seed=0)._targets(*fetch_data.split(validation=True))
    with torch.no_grad():
        kept = float(((model.member_outputs(v_inputs).mean(0) - v_targets) ** 2).mean())
    assert kept == pytest.approx(min(errors), rel=1e-5)
    # Patience 0 always runs the full budget.
    torch.manual_seed(0)
    full = ModelTrainer(DynamicsModel(10, 4, hidden=(200, 200)), ModelTrainingConfig(steps=600, patience=0), seed=0).fit(
        fetch_data
    )
    assert full.steps == 600 and len(full.curve) == 12


def test_gate_stays_shut_for_an_untrained_model_and_a_strict_threshold(fetch_data):
    torch.manual_seed(0)
    model = DynamicsModel(10, 4, hidden=(16,))
    result = ModelTrainer(model, ModelTrainingConfig(steps=1, gate_threshold=1e-6), seed=0).fit(fetch_data)
    assert not result.accurate
    assert result.relative_error > 1e-6


def test_validation_split_is_fixed_when_data_is_added():
    data = TransitionData(2, 1, val_fraction=0.5, seed=3)
    for i in range(20):
        data.add(np.full(2, i), np.zeros(1), np.full(2, i + 1))
    held_out = set(data.split(validation=True)[0][:, 0])
    for i in range(20, 2000):
        data.add(np.full(2, i), np.zeros(1), np.full(2, i + 1))
    assert held_out <= set(data.split(validation=True)[0][:, 0])
    assert not held_out & set(data.split(validation=False)[0][:, 0])
    assert len(data) == 2000 and 0 not in held_out


def test_normalizer_round_trip_and_constant_features():
    x = np.random.default_rng(0).normal(3.0, 2.0, size=(500, 3))
    x[:, 2] = 7.0
    norm = Normalizer(3)
    norm.fit(x)
    z = norm.normalize(torch.as_tensor(x, dtype=torch.float32))
    assert torch.allclose(z[:, :2].mean(0), torch.zeros(2), atol=1e-4)
    assert torch.allclose(z[:, :2].std(0), torch.ones(2), atol=1e-2)
    assert torch.all(z[:, 2] == 0)
    np.testing.assert_allclose(norm.denormalize(z).numpy(), x, atol=1e-5)


def test_ensemble_predicts_the_mean_of_its_members():
    torch.manual_seed(0)
    model = DynamicsModel(5, 2, hidden=(8,), ensemble=3)
    obs, act = torch.randn(4, 5), torch.randn(4, 2)
    members = model.member_outputs(model.normalized_inputs(obs, act))
    assert members.shape == (3, 4, 5)
    torch.testing.assert_close(model(obs, act), obs + model.target_norm.denormalize(members.mean(0)))
    assert model.predict(obs.numpy(), act.numpy()).shape == (4, 5)
