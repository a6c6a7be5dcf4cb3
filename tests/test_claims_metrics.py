"""Every metric and relation a claim can use, on synthetic logs, in both directions: data
that says what the check says makes it hold, data that says otherwise makes it fail."""

import itertools

import numpy as np
import pandas as pd
import pytest
import yaml

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import load_suite
from reachbench.reports.claims import evaluate_claim
from reachbench.reports.data import SuiteData
from reachbench.reports.metrics import MetricSpec, RunData, compute_metric, goals_reached
from reachbench.reports.report_spec import load_declarations
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_suite_logs

SEEDS = [0, 1, 2, 3, 4]
_dirs = itertools.count()


def suite_file(tmp_path, checks, sweep=False, figures=(), horizon=50):
    """Two labelled oracle entries (`good`, `bad`), or one swept over `gain` under two rewards."""
    if sweep:
        algorithms = [{"name": "oracle", "label": "planner", "axes": {"gain": [1.0, 2.0, 4.0, 8.0]}}]
        env = {"reward": ["dense", "sparse"], "horizon": horizon}
    else:
        algorithms = [{"name": "oracle", "label": "good"}, {"name": "oracle", "label": "bad", "params": {"gain": 5.0}}]
        env = {"reward": "dense", "horizon": horizon}
    path = tmp_path / f"suite{next(_dirs)}.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "claims",
                "algorithms": algorithms,
                "env": env,
                "seeds": SEEDS,
                "budget": {"steps": 5000},
                "evaluation": {"every": 1000, "episodes": 10},
                "figures": list(figures),
                "claims": [{"id": "T", "section": "t", "text": "t", "checks": checks}],
            }
        )
    )
    return path


def check_result(tmp_path, check, make, sweep=False, reachability=True):
    suite = load_suite(suite_file(tmp_path, [check], sweep))
    claim = load_declarations(suite).claims[0]
    results = tmp_path / f"results{next(_dirs)}"
    write_suite_logs(suite, results, make, reachability=reachability)
    return evaluate_claim(claim, SuiteData(suite, ResultStore(results))).checks[0]


def evals(successes, reached=None, returns=None):
    """Evaluations every 1000 steps (and 20 episodes) with these success rates (over 1000
    goals, so that rates are not rounded)."""
    reached = reached or [None] * len(successes)
    returns = returns or [-10.0] * len(successes)
    return [
        evaluation(1000 * i, 20 * i, s, mean_return=r, reached=h, goals=1000)
        for i, (s, r, h) in enumerate(zip(successes, returns, reached))
    ]


def by_label(good, bad):
    """A maker giving `good(seed)` to the `good` runs and `bad(seed)` to the `bad` ones."""
    return lambda run: (good if run.label == "good" else bad)(run.config.seed)


def jitter(seed, scale):
    return scale * (seed - 2) / 2  # -scale..scale over the five seeds, mean 0


# ---------------------------------------------------------------- reachability


def test_reachability_metrics_read_reached_rate_and_are_missing_in_older_logs():
    evaluations = pd.DataFrame(evals([0.0, 0.2, 0.4], reached=[0.0, 0.6, 1.0]))
    run = RunData(pd.DataFrame(), evaluations, 3000)
    assert compute_metric(run, MetricSpec(name="final_eval_reached")) == 1.0
    assert compute_metric(run, MetricSpec(name="final_eval_success")) == 0.4
    assert compute_metric(run, MetricSpec(name="eval_reached_auc")) == pytest.approx(1.6 / 3)
    assert compute_metric(run, MetricSpec(name="eval_reached_at_episode", episode=25)) == 0.6
    old = RunData(pd.DataFrame(), evaluations.drop(columns=["reached_rate", "reached"]), 3000)
    for name in ("final_eval_reached", "eval_reached_auc", "eval_reached_at_episode"):
        assert np.isnan(compute_metric(old, MetricSpec(name=name)))


@pytest.mark.parametrize("reached, verdict", [(1.0, "holds"), (0.5, "fails")])
def test_final_eval_reached_threshold(tmp_path, reached, verdict):
    # Final-step success stays at 0.3 either way: only reachability decides.
    make = lambda run: ([], evals([0.0, 0.3, 0.3], reached=[0.0, reached - 0.01 * run.config.seed, reached]))  # noqa: E731
    check = {"metric": "final_eval_reached", "select": {"label": "good"}, "at_least": 0.9}
    assert check_result(tmp_path, check, make).verdict == verdict


def test_reachability_of_older_logs_is_missing_not_zero(tmp_path):
    make = lambda run: ([], evals([0.0, 1.0, 1.0]))  # noqa: E731
    check = {"metric": "final_eval_reached", "select": {"label": "good"}, "at_most": 0.5}
    result = check_result(tmp_path, check, make, reachability=False)
    assert result.verdict == "inconclusive"  # as zeros it would hold
    assert "select: 5 without a value" in result.reason


@pytest.mark.parametrize("good, bad, verdict", [(0.9, 0.3, "holds"), (0.3, 0.9, "fails")])
def test_eval_reached_auc_comparison(tmp_path, good, bad, verdict):
    curve = lambda level: lambda seed: ([], evals([0.1, 0.1, 0.1], reached=[0.0, level + jitter(seed, 0.05), level]))  # noqa: E731
    check = {"metric": "eval_reached_auc", "better": {"label": "good"}, "worse": {"label": "bad"}}
    assert check_result(tmp_path, check, by_label(curve(good), curve(bad))).verdict == verdict


@pytest.mark.parametrize("level, verdict", [(1.0, "holds"), (0.4, "fails")])
def test_eval_reached_at_episode_threshold(tmp_path, level, verdict):
    # Reached at episode 20 (the second evaluation); the last evaluation does not count.
    make = lambda run: ([], evals([0.0, 0.0, 0.0], reached=[0.0, level, 0.0]))  # noqa: E731
    check = {"metric": {"name": "eval_reached_at_episode", "episode": 30}, "select": {"label": "good"}, "at_least": 0.9}
    assert check_result(tmp_path, check, make).verdict == verdict


# ---------------------------------------------------------------- ratio ("much faster")


def reaching_at(step):
    """Success 0 until `step`, then 1 (evaluations every 1000 steps up to 5000)."""
    return evals([1.0 if 1000 * i >= step else 0.0 for i in range(6)])


@pytest.mark.parametrize(
    "good_at, bad_at, verdict",
    [
        ([1000, 2000, 2000, 2000, 2000], [4000, 4000, 5000, 5000, 4000], "holds"),  # ratio 0.4, below 2/3 on every seed
        ([4000, 4000, 5000, 4000, 4000], [4000, 5000, 5000, 5000, 5000], "fails"),  # ratio 0.88, above 2/3 on every seed
        ([1000, 4000, 1000, 4000, 2000], [3000, 4000, 3000, 5000, 4000], "inconclusive"),
    ],  # ratio 0.63, 3 seeds below, 2 above
)
def test_ratio_relation_for_much_faster(tmp_path, good_at, bad_at, verdict):
    make = by_label(lambda seed: ([], reaching_at(good_at[seed])), lambda seed: ([], reaching_at(bad_at[seed])))
    check = {
        "metric": {"name": "steps_to_success", "threshold": 0.9},
        "better": {"label": "good"},
        "worse": {"label": "bad"},
        "relation": "ratio",
        "max_ratio": 0.6667,
    }
    result = check_result(tmp_path, check, make)
    assert result.verdict == verdict
    assert result.paired and "at most 0.6667 x" in result.description
    assert f"ratio of means {np.mean(good_at) / np.mean(bad_at):.3g}" in result.reason
    # The test is on the per-seed difference 0.6667 x worse - better (> 0: the claim's way).
    differences = 0.6667 * np.array(bad_at) - np.array(good_at)
    np.testing.assert_allclose(result.differences, differences)
    assert (result.lean_holds, result.lean_fails) == (int(np.sum(differences > 0)), int(np.sum(differences < 0)))
    assert result.estimate.estimate == pytest.approx(np.mean(good_at) - np.mean(bad_at))
    # Five seeds leaning one way give the exact test's smallest p, 1/32.
    if verdict == "holds":
        assert result.p_holds == pytest.approx(1 / 32)
    if verdict == "fails":
        assert result.p_fails == pytest.approx(1 / 32)
    if verdict == "inconclusive":
        assert result.p_holds > 0.05 and result.p_fails > 0.05


def test_ratio_reason_counts_censored_seeds(tmp_path):
    never = evals([0.0] * 6)  # censored at budget + one period: 6000
    make = by_label(lambda seed: ([], reaching_at(1000)), lambda seed: ([], never))
    check = {
        "metric": "steps_to_success",
        "better": {"label": "good"},
        "worse": {"label": "bad"},
        "relation": "ratio",
        "max_ratio": 0.5,
    }
    result = check_result(tmp_path, check, make)
    # A censored seed counts at the horizon (min(T, 6000)): 1000 <= 0.5 x 6000 on every seed.
    assert result.verdict == "holds" and result.p_holds == pytest.approx(1 / 32)
    assert "ratio of means 0.167" in result.reason
    assert "worse: 5 of 5 censored at 6000" in result.reason
    assert "worse: restricted mean 6000 [6000, 6000] up to 6000, 5 censored" in result.reason


@pytest.mark.parametrize(
    "check, message",
    [
        ({"relation": "ratio"}, "exactly one of max_ratio, min_ratio"),
        ({"relation": "ratio", "min_ratio": 1.5}, "lower-is-better: its ratio bound is max_ratio"),
        ({"max_ratio": 0.5}, "max_ratio and min_ratio need relation: ratio"),
        ({"relation": "ratio", "max_ratio": 0.5, "margin": 1.0}, "not margin"),
    ],
)
def test_ratio_declarations_are_validated(tmp_path, check, message):
    full = {"metric": "steps_to_success", "better": {"label": "good"}, "worse": {"label": "bad"}, **check}
    with pytest.raises(ReachbenchError, match=message):
        load_declarations(load_suite(suite_file(tmp_path, [full])))


# ---------------------------------------------------------------- margins


def returns_of(level, spread=0.1):
    return lambda seed: ([], evals([1.0, 1.0], returns=[-50.0, level + jitter(seed, spread)]))


@pytest.mark.parametrize("better_level, verdict", [(-10.5, "holds"), (-13.0, "fails")])
def test_horizon_scaled_margin(tmp_path, better_level, verdict):
    # margin 0.02 x horizon 50 = 1.0 return unit: -10.5 is within it of -10, -13 is not.
    check = {
        "metric": "final_eval_return",
        "better": {"label": "good"},
        "worse": {"label": "bad"},
        "relation": "not_worse",
        "margin": 0.02,
        "margin_scale": "horizon",
    }
    result = check_result(tmp_path, check, by_label(returns_of(better_level), returns_of(-10.0)))
    assert result.verdict == verdict
    assert "margin 1;" in result.reason
    # Every seed is 0.5 above (or 2 below) the margin's line -1: the exact test's smallest p.
    assert (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32)
    np.testing.assert_allclose(result.differences, [better_level + 10.0 + 1.0] * 5)


def test_a_horizon_scaled_margin_needs_one_horizon(tmp_path):
    check = {
        "metric": "final_eval_return",
        "better": {"label": "good"},
        "worse": {"label": "bad"},
        "relation": "not_worse",
        "margin": 0.02,
        "margin_scale": "horizon",
    }
    with pytest.raises(
        ReachbenchError,
        match=r"claims\[0\]\.checks\[0\]\.margin_scale: horizon needs one episode length on both sides \(found 50, 100\)",
    ):
        load_declarations(load_suite(suite_file(tmp_path, [check], horizon=[50, 100])))


@pytest.mark.parametrize("better_level, verdict", [(-6.0, "holds"), (-9.0, "fails")])
def test_margin_relative_to_the_worse_mean(tmp_path, better_level, verdict):
    # "Much better": at least 25% of the reference's distance from the best return (0).
    check = {
        "metric": "final_eval_return",
        "better": {"label": "good"},
        "worse": {"label": "bad"},
        "margin": 0.25,
        "margin_scale": "worse_mean",
    }
    result = check_result(tmp_path, check, by_label(returns_of(better_level), returns_of(-10.0)))
    assert result.verdict == verdict
    assert "margin 2.5;" in result.reason
    # 4 above the reference is 1.5 beyond the margin on every seed; 1 above it is 1.5 short.
    np.testing.assert_allclose(result.differences, [better_level + 10.0 - 2.5] * 5)
    assert result.effect == pytest.approx(better_level + 10.0 - 2.5)


def test_a_better_check_fails_when_the_improvement_is_surely_below_its_margin(tmp_path):
    # Better on every seed, but by 0.05 where the claim says "a great deal" (0.2).
    auc = lambda level: lambda seed: ([], evals([level + jitter(seed, 0.01)] * 3))  # noqa: E731
    check = {"metric": "eval_success_auc", "better": {"label": "good"}, "worse": {"label": "bad"}, "margin": 0.2}
    result = check_result(tmp_path, check, by_label(auc(0.55), auc(0.5)))
    assert result.estimate.low > 0 and result.estimate.estimate == pytest.approx(0.05)
    assert result.verdict == "fails" and result.lean_fails == 5 and result.p_fails == pytest.approx(1 / 32)
    assert check_result(tmp_path, check, by_label(auc(0.9), auc(0.5))).verdict == "holds"


# ---------------------------------------------------------------- episode windows


def alternating(count, td3, mpc, length=5):
    """`count` episodes alternating MPC (even) and TD3 (odd); td3/mpc(i) give (return, success)."""
    return [episode(i, "td3" if i % 2 else "mpc", *(td3 if i % 2 else mpc)(i // 2 + 1), length=length) for i in range(count)]


def test_window_metrics_number_an_actors_own_episodes_from_one():
    frame = pd.DataFrame(alternating(8, td3=lambda k: (-float(k), k % 2 == 0), mpc=lambda k: (-100.0, False)))
    run = RunData(frame, pd.DataFrame(), 0)
    # TD3's own episodes 1..4 have returns -1..-4 and succeed on even ones.
    assert compute_metric(run, MetricSpec(name="episode_success_rate", actor="td3", window=(2, 3))) == 0.5
    assert compute_metric(run, MetricSpec(name="episode_spread", actor="td3", window=(1, 4))) == pytest.approx(
        np.std([1, 2, 3, 4])
    )
    assert compute_metric(run, MetricSpec(name="episode_spread", quantity="success", actor="td3", window=(1, 4))) == 0.5
    assert compute_metric(run, MetricSpec(name="success_variability", actor="td3", window=(1, 4))) == pytest.approx(
        np.std([1, -1, 1])
    )
    # Default window: the second half of the actor's episodes (3 and 4).
    assert compute_metric(run, MetricSpec(name="episode_spread", actor="td3")) == pytest.approx(0.5)
    # A window the run never reached has no value, rather than a value over fewer episodes.
    assert np.isnan(compute_metric(run, MetricSpec(name="episode_success_rate", actor="td3", window=(2, 5))))
    # Older logs lack `reached`: missing, not zero.
    old = RunData(frame.drop(columns=["reached"]), pd.DataFrame(), 0)
    assert np.isnan(compute_metric(old, MetricSpec(name="episode_reached_rate", actor="td3", window=(1, 4))))


def test_a_window_in_real_steps_compares_runs_at_equal_real_steps():
    # MPC episodes of 10 steps (reach-break) between TD3 episodes of 50: TD3's episodes end at
    # steps 60, 120, 180, 240 and 300; its success flips from its 3rd episode on.
    td3_success = [True, True, False, True, False]
    records, step = [], 0
    for i in range(10):
        length = 50 if i % 2 else 10
        record = episode(i, "td3" if i % 2 else "mpc", -10.0, td3_success[i // 2] if i % 2 else True, length=length)
        records.append({**record, "start_step": step, "end_step": step + length})
        step += length
    run = RunData(pd.DataFrame(records), pd.DataFrame(), 0)
    # TD3 episodes ending within steps 1-120 are its first two (both succeed); 1-300, all five.
    early = MetricSpec(name="episode_success_rate", actor="td3", window=(1, 120), window_unit="steps")
    assert compute_metric(run, early) == 1.0
    assert compute_metric(run, early.model_copy(update={"window": (1, 300)})) == pytest.approx(3 / 5)
    assert np.isnan(compute_metric(run, early.model_copy(update={"window": (1, 301)})))  # the run stopped at 300
    assert early.describe() == "episode_success_rate(steps 1-120) [td3]"


def stable_after(count, spread_late):
    """TD3 actor succeeds from its episode 100 on, with every other episode failing when `spread_late`."""
    td3 = lambda k: (-5.0, not (spread_late and k % 2)) if k >= 100 else (-40.0, False)  # noqa: E731
    return lambda seed: (alternating(count, td3=td3, mpc=lambda k: (-30.0, True)), evals([0.0, 1.0]))


@pytest.mark.parametrize("spread_late, verdict", [(False, "holds"), (True, "fails")])
def test_episode_spread_of_the_td3_actor_after_100_episodes(tmp_path, spread_late, verdict):
    check = {
        "metric": {"name": "episode_spread", "quantity": "success", "window": [100, 200], "actor": "td3"},
        "select": {"label": "good"},
        "at_most": 0.2,
    }
    assert check_result(tmp_path, check, lambda run: stable_after(400, spread_late)(run.config.seed)).verdict == verdict


@pytest.mark.slow
def test_a_window_the_runs_never_reached_is_inconclusive(tmp_path):
    check = {
        "metric": {"name": "episode_spread", "quantity": "success", "window": [100, 200], "actor": "td3"},
        "select": {"label": "good"},
        "at_most": 0.2,
    }
    result = check_result(tmp_path, check, lambda run: stable_after(300, False)(run.config.seed))  # 150 TD3 episodes
    assert result.verdict == "inconclusive" and "select: 5 without a value" in result.reason


@pytest.mark.parametrize("metric", ["episode_success_rate", "episode_reached_rate"])
@pytest.mark.parametrize("td3_rate, verdict", [(0.9, "holds"), (0.2, "fails")])
def test_td3_actor_rate_against_the_mpc_actors(tmp_path, metric, td3_rate, verdict):
    def make(run):
        rng = np.random.default_rng(run.config.seed)
        hits = lambda rate: lambda k: (-10.0, bool(rng.random() < rate))  # noqa: E731
        return alternating(80, td3=hits(td3_rate), mpc=hits(0.5)), evals([0.0, 1.0])

    check = {
        "metric": {"name": metric, "actor": "td3", "window": [1, 40]},
        "worse_metric": {"name": metric, "actor": "mpc", "window": [1, 40]},
        "better": {"label": "good"},
        "worse": {"label": "good"},
    }
    assert check_result(tmp_path, check, make).verdict == verdict


def test_goals_reached_counts_goal_changes_and_final_success():
    moving = episode(0, "mpc", -40.0, True, goal_changes=3)
    assert goals_reached(np.array(moving["goal"]), True) == 4
    assert goals_reached(np.array(moving["goal"]), False) == 3
    assert goals_reached(np.array(episode(0, "td3", -5.0, False)["goal"]), False) == 0
    frame = pd.DataFrame([moving, episode(1, "mpc", -9.0, False)])
    # -40 over 4 goals; an episode that reached none counts its return against one goal.
    assert compute_metric(RunData(frame, pd.DataFrame(), 0), MetricSpec(name="return_per_goal", window=(1, 2))) == pytest.approx(
        (-10 - 9) / 2
    )
    assert compute_metric(RunData(frame, pd.DataFrame(), 0), MetricSpec(name="episode_return", window=(1, 2))) == pytest.approx(
        (-40 - 9) / 2
    )
    assert compute_metric(RunData(frame, pd.DataFrame(), 0), MetricSpec(name="episode_return", window=(2, 2))) == pytest.approx(
        -9
    )


@pytest.mark.slow
@pytest.mark.parametrize("td3_return, verdict", [(-6.0, "holds"), (-15.0, "fails")])
def test_return_per_goal_compares_reach_next_episodes_per_goal(tmp_path, td3_return, verdict):
    # The MPC actor reaches 4 goals per episode for -40 (-10 a goal); TD3 one goal each.
    def make(run):
        records = [
            episode(i, "td3", td3_return + jitter(run.config.seed, 0.5), True, length=20)
            if i % 2
            else episode(i, "mpc", -40.0 + jitter(run.config.seed, 1.0), True, length=20, goal_changes=3)
            for i in range(40)
        ]
        return records, evals([0.0, 1.0])

    metric = {"name": "return_per_goal", "actor": "td3", "window": [1, 20]}
    check = {
        "metric": metric,
        "worse_metric": {**metric, "actor": "mpc"},
        "better": {"label": "good"},
        "worse": {"label": "good"},
    }
    assert check_result(tmp_path, check, make).verdict == verdict
    # On the whole-episode return TD3 wins either way: MPC's episodes add up four goals' returns.
    # (Per goal has the opposite bias where an actor holds its one goal for the rest of the
    # episode: the holding counts against that goal. C6 compares episode returns, as Fig. 4a.)
    plain = {
        "metric": {"name": "final_return", "actor": "td3", "last": 20},
        "worse_metric": {"name": "final_return", "actor": "mpc", "last": 20},
        "better": {"label": "good"},
        "worse": {"label": "good"},
    }
    assert check_result(tmp_path, plain, make).verdict == "holds"


def fluctuating(success_flips, distance_scaled):
    """TD3 episodes whose success flips (or not) and whose goal distance varies; the return
    is -100 x distance when `distance_scaled` (a dense return), else a constant -10."""

    def make(seed):
        records = []
        for i in range(60):
            distance = 0.05 + 0.2 * ((i * 7 + seed) % 5) / 4
            success = bool(i % 2) if success_flips else True
            ret = -100.0 * distance if distance_scaled else -10.0
            records.append(episode(i, "td3", ret, success, distance=distance, length=5))
        return records, evals([0.0, 1.0])

    return make


@pytest.mark.parametrize("stable_is_better, verdict", [(True, "holds"), (False, "fails")])
def test_success_variability(tmp_path, stable_is_better, verdict):
    make = by_label(fluctuating(not stable_is_better, True), fluctuating(stable_is_better, True))
    check = {"metric": {"name": "success_variability", "actor": "td3"}, "better": {"label": "good"}, "worse": {"label": "bad"}}
    assert check_result(tmp_path, check, make).verdict == verdict


@pytest.mark.slow
@pytest.mark.parametrize("stable_is_better, verdict", [(True, "holds"), (False, "fails")])
def test_normalised_return_variability_ignores_goal_distance(tmp_path, stable_is_better, verdict):
    # A return proportional to the goal's distance is stable once normalised; a constant one is not.
    make = by_label(fluctuating(False, stable_is_better), fluctuating(False, not stable_is_better))
    check = {
        "metric": {"name": "normalised_return_variability", "actor": "td3"},
        "better": {"label": "good"},
        "worse": {"label": "bad"},
    }
    assert check_result(tmp_path, check, make).verdict == verdict
    # On the raw return the distance-scaled one looks unstable: the reverse verdict.
    raw = {**check, "metric": {"name": "return_variability", "actor": "td3"}}
    assert check_result(tmp_path, raw, make).verdict == ("fails" if verdict == "holds" else "holds")


@pytest.mark.parametrize(
    "metric, message",
    [
        ({"name": "final_return", "window": [1, 2]}, "window belongs to an episode-window metric"),
        ({"name": "episode_spread", "window": [5, 2]}, r"needs 1 <= first <= last"),
        ({"name": "success_variability", "quantity": "return"}, "quantity 'return' is not allowed for success_variability"),
        ({"name": "param_to_reach", "param": "gain"}, "param_to_reach needs param, of and level"),
        ({"name": "final_eval_success", "level": 0.9}, "belong to param_to_reach"),
        ({"name": "episode_spread", "window_unit": "steps"}, "window_unit steps needs a window"),
    ],
)
def test_metric_parameters_are_validated(tmp_path, metric, message):
    check = {"metric": metric, "select": {"label": "good"}, "at_least": 0.5}
    with pytest.raises(ReachbenchError, match=message):
        load_declarations(load_suite(suite_file(tmp_path, [check])))


# ---------------------------------------------------------------- param_to_reach


def sweep_maker(dense_from, sparse_from):
    """Final success 1 from the given gain on (per reward); None: never."""

    def make(run):
        reaches_from = dense_from if run.config.env.reward == "dense" else sparse_from
        gain = run.config.params["gain"]
        success = 1.0 if reaches_from is not None and gain >= reaches_from[run.config.seed] else 0.2
        return [], evals([0.0, success])

    return make


TO_REACH = {"name": "param_to_reach", "param": "gain", "of": "final_eval_success", "level": 0.9}


@pytest.mark.slow
@pytest.mark.parametrize(
    "dense_from, sparse_from, verdict",
    [([1, 2, 2, 1, 2], [8, 8, 4, 8, 8], "holds"), ([8, 4, 8, 8, 4], [1, 2, 1, 1, 2], "fails")],
)
def test_param_to_reach_in_a_comparison(tmp_path, dense_from, sparse_from, verdict):
    check = {"metric": TO_REACH, "better": {"env.reward": "dense"}, "worse": {"env.reward": "sparse"}}
    result = check_result(tmp_path, check, sweep_maker(dense_from, sparse_from), sweep=True)
    assert result.verdict == verdict and result.seeds == {"better": 5, "worse": 5} and result.paired
    # The estimate is better - worse in the metric's units; lower is better, so the test is on
    # worse - better per seed.
    assert result.estimate.estimate == pytest.approx(np.mean(dense_from) - np.mean(sparse_from))
    np.testing.assert_allclose(result.differences, np.array(sparse_from) - np.array(dense_from))


@pytest.mark.slow
def test_param_to_reach_censors_a_seed_that_never_gets_there(tmp_path):
    check = {"metric": TO_REACH, "select": {"env.reward": "sparse"}, "at_least": 10.0}
    result = check_result(tmp_path, check, sweep_maker([1] * 5, [8, 8, 99, 99, 99]), sweep=True)
    # Two seeds reach at 8, three never: censored at twice the largest gain tried (16).
    assert result.estimate.estimate == pytest.approx((8 + 8 + 16 * 3) / 5)
    assert "select: 3 of 5 censored at 16" in result.reason


@pytest.mark.slow
def test_param_to_reach_needs_the_param_to_be_an_axis(tmp_path):
    check = {
        "metric": {**TO_REACH, "param": "learning_rate"},
        "better": {"env.reward": "dense"},
        "worse": {"env.reward": "sparse"},
    }
    with pytest.raises(
        ReachbenchError, match=r"suite\d+\.yaml: claims\[0\]\.checks\[0\]\.metric\.param: 'params\.learning_rate' is not an axis"
    ):
        load_declarations(load_suite(suite_file(tmp_path, [check], sweep=True)))


@pytest.mark.parametrize(
    "good_at, bad_at, relation, verdict",
    [  # 99999: never reaches 90%, so the seed sits at the horizon, budget + one period = 6000 steps.
        # Restricted at the horizon, a censored seed is what it is: not there within the budget.
        ([99999] * 5, [99999] * 5, "ratio", "fails"),  # both 6000: not 2/3 of the other's time within the budget
        ([5000] * 5, [99999] * 5, "ratio", "fails"),  # 5000 against 6000 (ratio 0.83) on every seed
        ([99999] * 5, [1000] * 5, "ratio", "fails"),  # the better side never got there, the worse did
        ([1000] * 5, [99999] * 5, "ratio", "holds"),  # 1000 against 6000 or more: the ratio is smaller still
        ([99999] * 5, [99999] * 5, "better", "inconclusive"),  # tied on every seed: leans neither way
        ([99999, 99999, 99999, 5000, 5000], [1000] * 5, "better", "fails"),
        ([2000] * 5, [4000, 4000, 4000, 99999, 99999], "better", "holds"),
        # 4000 faster on three seeds, 1000 slower on two (at the horizon): p = 4/32, no verdict either way.
        ([1000, 1000, 1000, 99999, 99999], [5000] * 5, "better", "inconclusive"),
    ],
)
def test_censored_seeds_count_at_the_horizon(tmp_path, good_at, bad_at, relation, verdict):
    make = by_label(lambda seed: ([], reaching_at(good_at[seed])), lambda seed: ([], reaching_at(bad_at[seed])))
    check = {"metric": {"name": "steps_to_success", "threshold": 0.9}, "better": {"label": "good"}, "worse": {"label": "bad"}}
    if relation == "ratio":
        check.update(relation="ratio", max_ratio=0.6667)
    result = check_result(tmp_path, check, make)
    assert result.verdict == verdict, result.reason
    good, bad = np.minimum(good_at, 6000), np.minimum(bad_at, 6000)
    oriented = 0.6667 * bad - good if relation == "ratio" else bad - good  # lower is better
    np.testing.assert_allclose(result.differences, oriented)
    for side, at in (("better", good_at), ("worse", bad_at)):
        censored = sum(a == 99999 for a in at)
        assert (f"{side}: {censored} of 5 censored at 6000" in result.reason) == (censored > 0)
    if good_at == [1000, 1000, 1000, 99999, 99999]:
        assert result.p_holds == pytest.approx(4 / 32) and result.lean == "holds"
    if good_at == bad_at and relation == "better":
        assert result.lean == "neither" and result.p_holds == result.p_fails == 1.0


@pytest.mark.slow
@pytest.mark.parametrize(
    "at, bound, verdict",
    [
        ([1000, 2000, 1000, 2000, 1000], 3000, "holds"),
        # Two seeds never got there (6000, past the bound): three lean holds, two fails, p = 4/32.
        ([1000, 2000, 99999, 99999, 1000], 5000, "inconclusive"),
        ([4000, 5000, 99999, 99999, 4000], 2000, "fails"),
    ],  # past the bound on every seed, censored or not
)
def test_a_threshold_on_a_censored_metric_counts_censored_seeds_at_the_horizon(tmp_path, at, bound, verdict):
    make = lambda run: ([], reaching_at(at[run.config.seed]))  # noqa: E731
    check = {"metric": {"name": "steps_to_success", "threshold": 0.9}, "select": {"label": "good"}, "at_most": bound}
    result = check_result(tmp_path, check, make)
    assert result.verdict == verdict, result.reason
    np.testing.assert_allclose(result.differences, bound - np.minimum(at, 6000))  # oriented: bound - value
    if verdict == "inconclusive":
        assert result.p_holds == pytest.approx(4 / 32) and "select: 2 of 5 censored at 6000" in result.reason


def test_a_metric_is_one_registered_function(monkeypatch):
    """Registering a function by name is all it takes for a suite file to use it: the spec
    validates it, `compute_metric` computes it, its direction decides which way a check reads,
    and the suite files' JSON Schema lists it."""
    from reachbench.reports import metrics

    monkeypatch.setattr(metrics, "METRICS", dict(metrics.METRICS))

    @metrics.metric("best_eval_success", label=lambda spec: "(max over evaluations)")
    def best_eval_success(run: RunData, spec: MetricSpec) -> float:
        return float(run.evaluations["success_rate"].max())

    evaluations = pd.DataFrame([evaluation(step, step // 50, success) for step, success in [(0, 0.0), (500, 0.8), (1000, 0.6)]])
    spec = MetricSpec(name="best_eval_success")
    assert compute_metric(RunData(pd.DataFrame(), evaluations, 1000), spec) == pytest.approx(0.8)
    assert metrics.higher_is_better(spec) and spec.describe() == "best_eval_success(max over evaluations)"
    assert "best_eval_success" in MetricSpec.model_json_schema()["$defs"]["MetricSpec"]["properties"]["name"]["enum"]
    with pytest.raises(ValueError, match="registered twice"):
        metrics.metric("best_eval_success")(best_eval_success)
    with pytest.raises(ValueError, match=r"unknown metric 'worst_eval_success' \(allowed: final_eval_success, "):
        MetricSpec(name="worst_eval_success")


def test_the_registry_keeps_every_metric_suite_files_name():
    """The names, kinds and directions of before the registry, so old suite files read the same."""
    from reachbench.reports.metrics import METRICS

    assert list(METRICS) == [
        "final_eval_success",
        "eval_success_auc",
        "eval_return_auc",
        "reached_success",
        "steps_to_success",
        "eval_success_at_episode",
        "final_eval_return",
        "final_eval_reached",
        "eval_reached_auc",
        "eval_reached_at_episode",
        "final_return",
        "return_variability",
        "success_variability",
        "normalised_return_variability",
        "episode_spread",
        "episode_success_rate",
        "episode_reached_rate",
        "episode_return",
        "return_per_goal",
        "param_to_reach",
        "param_mean",
    ]
    lower_is_better = {n for n, m in METRICS.items() if not m.higher_is_better}
    assert lower_is_better == {
        "steps_to_success",
        "return_variability",
        "success_variability",
        "normalised_return_variability",
        "episode_spread",
        "param_to_reach",
    }
    assert {n: m.area_of for n, m in METRICS.items() if m.area_of} == {
        "eval_success_auc": "success_rate",
        "eval_return_auc": "mean_return",
        "eval_reached_auc": "reached_rate",
    }
    assert {n for n, m in METRICS.items() if m.episodes_only} == {
        "final_return",
        "return_variability",
        "success_variability",
        "normalised_return_variability",
        "episode_spread",
        "episode_success_rate",
        "episode_reached_rate",
        "episode_return",
        "return_per_goal",
    }
    assert {n for n, m in METRICS.items() if m.sweep} == {"param_to_reach", "param_mean"}
