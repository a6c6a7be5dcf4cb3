import numpy as np
import pytest
import torch

from reachbench.algorithms.mbmf import MBMFMPC, MPC, Virtual
from reachbench.components.planning import Planner
from reachbench.core.config import resolve_run_config
from reachbench.core.errors import BudgetExhausted
from reachbench.core.protocol import RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import read_run

FAST = {"candidates": 64, "plan_horizon": 3, "model_steps": 50, "model_hidden": [32, 32], "warmup_steps": 60}
FAST_TD3 = {**FAST, "net_arch": [32, 32], "batch_size": 32, "learning_starts": 32, "updates_per_step": 1}


class ProportionalPlanner(Planner):
    """Known-good actions (the oracle's), so episode semantics do not depend on learning."""

    def __init__(self):
        self.resets = 0

    def reset(self, batch_size=1):
        self.resets += 1

    def plan(self, obs, goal):
        actions = np.zeros((len(obs), 4), dtype=np.float32)
        actions[:, :3] = np.clip(10.0 * (goal - obs[:, :3]), -1, 1)
        return actions


class Log:
    def __init__(self):
        self.model_records, self.loss_records = [], []

    def model(self, **values):
        self.model_records.append(values)

    def losses(self, **values):
        self.loss_records.append(values)


def _build(cls, params, budget=10_000, horizon=50, reward="sparse"):
    torch.manual_seed(0)
    episodes = []
    recorder = RealStepRecorder(make_env(EnvSpec(horizon=horizon, reward=reward)), budget, episodes.append)
    recorder.reset(seed=0)
    algo = cls(cls.Config.model_validate(params), recorder, 0, Log())
    return algo, recorder, episodes


@pytest.mark.parametrize("task", ["reach-break", "reach-stop", "reach-next"])
def test_mpc_episode_follows_the_task_setting(task):
    algo, recorder, episodes = _build(MPC, {**FAST, "task": task})
    algo.warmup()
    assert [e.actor for e in episodes] == ["random", "random"] and len(algo.data) == 60
    algo.planner = ProportionalPlanner()
    before = recorder.real_steps
    algo.mpc_episode()
    episode = episodes[-1]
    assert episode.actor == "mpc" and len(episodes) == 3
    goals = np.unique(episode.goal, axis=0)
    distances = np.linalg.norm(episode.grip - episode.goal, axis=1)
    if task == "reach-break":
        # Ends on the first step within the success radius, well before the step limit.
        assert episode.success and episode.length < 50
        assert np.all(distances[:-1] >= 0.05) and distances[-1] < 0.05
        assert recorder.real_steps - before == episode.length
    elif task == "reach-stop":
        assert episode.length == 50 and episode.success and len(goals) == 1
        first = int(np.argmax(distances < 0.05))
        # Every action after the goal was reached holds the end effector (zero motion).
        act = algo.data._act[: len(algo.data)]
        assert np.all(act[before + first :] == 0) and np.any(act[before : before + first] != 0)
        assert np.all(np.linalg.norm(episode.grip[first:] - episode.grip[first], axis=1) < 0.02)
    else:
        # A new goal every time the goal is reached, until the step limit.
        assert episode.length == 50 and len(goals) >= 3
        changes = np.flatnonzero(np.any(episode.goal[1:] != episode.goal[:-1], axis=1)) + 1
        assert len(changes) == len(goals) - 1
        for i in changes:
            assert np.linalg.norm(episode.grip[i - 1] - episode.goal[i - 1]) < 0.05  # the old one was reached
        assert np.all(np.linalg.norm(episode.goal[-1] - algo.initial_grip) <= 0.15 * np.sqrt(3))


@pytest.mark.parametrize("experience", ["mpc", "td3", "both"])
def test_td3_replay_holds_only_the_chosen_actors_real_transitions(experience):
    algo, recorder, episodes = _build(MBMFMPC, {**FAST_TD3, "experience": experience, "task": "reach-stop"}, horizon=20)
    algo.warmup()
    algo.fit_model()
    algo.mpc_episode()
    algo.replay.start_episode()
    algo.td3_episode()
    lengths = {e.actor: e.length for e in episodes if e.actor in ("mpc", "td3")}
    assert lengths == {"mpc": 20, "td3": 20}
    expected = {"mpc": 20, "td3": 20, "both": 40}[experience]
    assert len(algo.replay) == expected
    # The replay's transitions are exactly the chosen actors' real ones, in order.
    real_obs = algo.data._obs[: len(algo.data)]
    offsets = {"mpc": [60], "td3": [80], "both": [60, 80]}[experience]
    expected_obs = np.concatenate([real_obs[o : o + 20] for o in offsets])
    np.testing.assert_array_equal(algo.replay.gather(np.arange(len(algo.replay)))["obs"], expected_obs)
    assert recorder.virtual_steps == 0  # virtual_updates defaults to 0


def test_virtual_updates_run_only_while_the_model_passes_its_gate():
    params = {**FAST_TD3, "experience": "both", "virtual_updates": 2, "learning_starts": 8}
    for threshold, expect_virtual in ((1e-9, False), (10.0, True)):
        algo, recorder, _ = _build(MBMFMPC, {**params, "gate_threshold": threshold}, horizon=20)
        algo.warmup()
        algo.fit_model()
        algo.mpc_episode()
        if expect_virtual:
            # one real + two virtual updates per update round, 32 transitions per virtual batch
            assert algo.model_accurate and recorder.virtual_steps > 0 and recorder.virtual_steps % 64 == 0
            assert algo.td3.updates == 3 * recorder.virtual_steps // 64
        else:
            assert not algo.model_accurate and recorder.virtual_steps == 0 and algo.td3.updates > 0


@pytest.mark.parametrize("mode", ["real", "actor", "random"])
def test_virtual_transitions_of_the_variants_are_model_predictions_with_the_task_reward(mode):
    algo, _, _ = _build(MBMFMPC, {**FAST_TD3, "virtual_action": mode}, horizon=20)
    algo.warmup()
    algo.fit_model()
    algo.mpc_episode()
    batch = algo.agent.sample()
    virtual = algo.virtual_batch(batch)
    np.testing.assert_array_equal(virtual["obs"], batch["obs"])
    np.testing.assert_array_equal(virtual["goal"], batch["goal"])
    if mode == "real":  # Alg. 2 literally: (s, a, r-hat, s-hat)
        np.testing.assert_array_equal(virtual["action"], batch["action"])
    else:
        assert not np.array_equal(virtual["action"], batch["action"]) and np.all(np.abs(virtual["action"]) <= 1)
    np.testing.assert_allclose(virtual["next_obs"], algo.model.predict(batch["obs"], virtual["action"]), rtol=1e-6)
    np.testing.assert_array_equal(virtual["reward"], algo.task.compute_reward(virtual["next_obs"][:, :3], batch["goal"]))


@pytest.mark.slow
def test_virtual_td3_never_sees_a_real_transition():
    algo, recorder, episodes = _build(
        Virtual, {**FAST_TD3, "gate_threshold": 10.0, "virtual_episodes": 2}, budget=150, horizon=30
    )
    with pytest.raises(BudgetExhausted):
        algo.train(150)
    assert {e.actor for e in episodes} == {"random", "mpc"}  # TD3 never acts in the real env
    assert recorder.real_steps == 150 and len(algo.data) == 150
    assert len(algo.replay) == recorder.virtual_steps > 0
    replay = algo.replay.gather(np.arange(len(algo.replay)))
    real_next = {tuple(row) for row in algo.data._next[: len(algo.data)]}
    assert not any(tuple(row) in real_next for row in replay["next_obs"])
    assert algo.td3.updates > 0


@pytest.mark.slow
def test_mbmf_mpc_run_logs_both_actors_and_the_model(results_dir):
    config = resolve_run_config(
        "mbmf-mpc",
        {**FAST_TD3, "virtual_updates": 1, "her": True, "gate_threshold": 10.0},
        {"horizon": 20, "reward": "sparse"},
        0,
        {"steps": 200},
        {"every": 100, "episodes": 4},
    )
    log = read_run(execute_run(config, results_dir))
    assert log.summary["real_steps"] == 200 and log.summary["virtual_steps"] > 0
    assert {"random", "mpc", "td3"} == set(log.episodes.actor)
    assert log.evaluations.step.tolist() == [0, 100, 200]
    assert not log.losses.empty
    assert {"val_mse", "no_change_mse", "relative_error", "accurate", "curve_val_error"} <= set(log.model.columns)


def test_literal_virtual_transitions_keep_the_replayed_action_and_reward_and_predict_the_next_state():
    """Alg. 2 line 13 as written: (s_t||g, a_t, r_t, T_phi(s_t, a_t)||g)."""
    algo, _, _ = _build(MBMFMPC, {**FAST_TD3, "her": True}, horizon=20)
    assert algo.config.virtual_action == "literal"  # the paper's version is the default
    algo.warmup()
    algo.fit_model()
    algo.mpc_episode()
    batch = algo.agent.sample()
    virtual = algo.virtual_batch(batch)
    for key in ("obs", "goal", "action", "reward"):
        np.testing.assert_array_equal(virtual[key], batch[key])
    np.testing.assert_allclose(virtual["next_obs"], algo.model.predict(batch["obs"], batch["action"]), rtol=1e-6)
    # The replayed reward is the real transition's, not one recomputed from the prediction.
    recomputed = algo.task.compute_reward(virtual["next_obs"][:, :3], batch["goal"])
    real = algo.task.compute_reward(batch["next_achieved"], batch["goal"])
    np.testing.assert_array_equal(virtual["reward"], real)
    assert virtual["reward"].dtype == np.float32 and recomputed.shape == real.shape


@pytest.mark.parametrize("refit", ["iteration", "episode"])
def test_the_paper_schedule_refits_the_model_once_per_iteration(refit):
    # Warm-up, then exactly two while-iterations (MPC + TD3 episode each); the third
    # iteration's refit happens before its first step hits the budget.
    algo, recorder, episodes = _build(MBMFMPC, {**FAST_TD3, "refit": refit, "task": "reach-stop"}, budget=60 + 4 * 20, horizon=20)
    fitted_before_episode = []
    fit = algo.fit_model

    def counting_fit():
        fitted_before_episode.append(recorder.episodes)
        return fit()

    algo.fit_model = counting_fit
    with pytest.raises(BudgetExhausted):
        algo.train(recorder.budget_steps)
    learning = [e for e in episodes if e.actor != "random"]
    assert [e.actor for e in learning] == ["mpc", "td3", "mpc", "td3"]
    third_iteration = len(episodes)
    if refit == "iteration":  # once per iteration, right before its MPC episode
        expected = [e.index for e in learning if e.actor == "mpc"] + [third_iteration]
    else:  # before every episode, MPC and TD3 alike
        expected = [e.index for e in learning] + [third_iteration]
    assert fitted_before_episode == expected and algo.fits == len(expected)


@pytest.mark.slow
def test_virtual_episodes_start_only_from_reset_states_of_the_real_env():
    algo, recorder, episodes = _build(
        Virtual, {**FAST_TD3, "gate_threshold": 10.0, "virtual_episodes": 3}, budget=150, horizon=30
    )
    assert algo.config.virtual_start == "reset"
    starts = []
    reset = algo.learned_env.reset

    def recording_reset(**kwargs):
        obs, info = reset(**kwargs)
        starts.append(obs["observation"].copy())
        return obs, info

    algo.learned_env.reset = recording_reset
    with pytest.raises(BudgetExhausted):
        algo.train(150)
    assert len(starts) >= 6
    reset_states = algo.reset_states()
    assert len(reset_states) >= 4  # warm-up and MPC episodes each began with a real reset
    for start in starts:
        assert np.min(np.abs(reset_states - start).max(axis=1)) < 1e-6
    # Real states reached by acting (the arm moved) are never starting points.
    moved = [s for s in algo.data.observations() if np.min(np.abs(reset_states - s).max(axis=1)) > 1e-3]
    assert len(moved) > 100
    for start in starts:
        assert np.min(np.abs(np.stack(moved) - start).max(axis=1)) > 1e-3


def test_virtual_start_any_draws_from_all_real_states():
    algo, _, _ = _build(Virtual, {**FAST_TD3, "virtual_start": "any"}, budget=150, horizon=30)
    algo.warmup()
    starts = np.stack([algo.learned_env.reset()[0]["observation"] for _ in range(20)])
    reset_states = algo.reset_states()
    off_reset = [np.min(np.abs(reset_states - s).max(axis=1)) > 1e-6 for s in starts]
    assert sum(off_reset) >= 15


@pytest.mark.parametrize("mode, predictions_per_round", [("literal", 1), ("real", 1), ("actor", 3), ("random", 3)])
def test_a_deterministic_virtual_batch_is_predicted_once_for_all_p_updates(mode, predictions_per_round):
    # P = 3: literal and real batches depend only on the replayed batch and T_phi, so one
    # prediction feeds all three updates; actor and random draw a new action each time.
    params = {
        **FAST_TD3,
        "experience": "both",
        "virtual_updates": 3,
        "learning_starts": 8,
        "gate_threshold": 10.0,
        "virtual_action": mode,
    }
    algo, _, _ = _build(MBMFMPC, params, horizon=20)
    algo.warmup()
    algo.fit_model()
    algo.mpc_episode()
    assert algo.model_accurate
    predicted, updated = [], []
    predict, update = algo.model.predict, algo.agent.update
    algo.model.predict = lambda obs, action: predicted.append(1) or predict(obs, action)
    algo.agent.update = lambda batch: updated.append(batch) or update(batch)
    algo.after_real_step()
    rounds = algo.config.td3.updates_per_step
    assert len(updated) == rounds * 4 and len(predicted) == rounds * predictions_per_round
    if predictions_per_round == 1:
        # The three virtual updates of a round see the very same transitions.
        for r in range(rounds):
            first, *rest = updated[4 * r + 1 : 4 * r + 4]
            assert all(all(np.array_equal(first[k], other[k]) for k in first) for other in rest)


@pytest.mark.parametrize("tie_break", ["none", "distance"])
def test_the_mpc_actor_takes_the_configured_tie_break(tie_break):
    algo, _, _ = _build(MBMFMPC, {**FAST_TD3, "tie_break": tie_break})
    assert algo.planner.tie_break == tie_break
    with pytest.raises(Exception, match="tie_break"):
        MBMFMPC.Config.model_validate({"tie_break": "nearest"})
