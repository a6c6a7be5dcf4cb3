"""The paper's re-encoded claims (issue 14: C4, C6, C7, C12, C13, C14), as the suite files
declare them, on synthetic logs in both directions: data that says what the paper says
makes the claim hold, data that contradicts it makes it fail."""

from pathlib import Path

import numpy as np
import pytest

from harness.reports.claims import ClaimResult, evaluate_claim
from harness.reports.data import SuiteData
from harness.reports.spec import load_declarations
from harness.reports.synthetic import episode, evaluation, write_suite_logs
from harness.store import ResultStore
from harness.suite import SuiteRun, load_suite

PAPER = Path(__file__).resolve().parent.parent / "suites" / "paper"


def claim_on(tmp_path, suite_name, claim_id, make) -> ClaimResult:
    """Evaluate the suite file's own claim `claim_id` on logs that `make` writes for its runs."""
    suite = load_suite(PAPER / f"{suite_name}.yaml")
    claim = next(c for c in load_declarations(suite).claims if c.id == claim_id)
    results = tmp_path / f"results-{suite_name}-{claim_id}"
    write_suite_logs(suite, results, make)
    return evaluate_claim(claim, SuiteData(suite, ResultStore(results)))


def jitter(run: SuiteRun, scale: float) -> float:
    return scale * (run.config.seed - 2) / 2  # -scale..scale over seeds 0-4, mean 0


def chained(records):
    """Give episodes of mixed lengths consecutive real-step spans."""
    step = 0
    for record in records:
        record["start_step"], step = step, step + record["length"]
        record["end_step"] = step
    return records


# ---------------------------------------------------------------- C4 (fig2)


def reaching_90_at(step, every=1000, last=30000):
    return [evaluation(s, s // 100, 1.0 if s >= step else 0.3) for s in range(0, last + 1, every)]


@pytest.mark.parametrize("td3_at, ddpg_at, verdict", [(3000, 6000, "holds"), (5000, 6000, "fails")])
def test_c4_td3_her_needs_at_most_two_thirds_of_ddpg_hers_steps(tmp_path, td3_at, ddpg_at, verdict):
    def make(run):
        if run.label not in ("td3-her", "ddpg-her"):
            return None
        base = td3_at if run.label == "td3-her" else ddpg_at
        return [], reaching_90_at(base + 1000 * round(jitter(run, 1)))

    result = claim_on(tmp_path, "fig2", "C4", make)
    assert result.verdict == verdict, result.checks[0].reason
    # Faster is not enough: 5000 against 6000 is faster, but not "much" (ratio 0.83 > 2/3).
    assert result.checks[0].probability_of_improvement.estimate > 0.5


# ---------------------------------------------------------------- C6, C7 (fig4)


def alternating_episodes(run, td3, mpc, count=400, mpc_length=100, td3_length=100, budget_steps=None, warmup=2):
    """Alg. 2's layout: `warmup` random-action episodes (its `warmup_steps`), then MPC and TD3
    episodes in turn; td3/mpc(k) give the actor's k-th own episode (from 1) as (return,
    success, goal changes). With `budget_steps`, the run stops there as a real one does: its
    last episode cut short (not complete)."""
    records, steps = [], 0
    for i in range(count):
        if i < warmup:
            records.append({**episode(i, "random", -50.0, False, length=mpc_length, goal_changes=0, points=2), "complete": True})
            steps += mpc_length
            continue
        j = i - warmup
        actor, make, length = ("td3", td3, td3_length) if j % 2 else ("mpc", mpc, mpc_length)
        if budget_steps is not None:
            if steps >= budget_steps:
                break
            length = min(length, budget_steps - steps)
        ret, success, changes = make(j // 2 + 1)
        record = episode(i, actor, ret, success, length=length, goal_changes=changes, points=changes + 2)
        records.append({**record, "complete": length == (td3_length if j % 2 else mpc_length)})
        steps += length
    return chained(records), [evaluation(0, 0, 0.0), evaluation(steps, len(records), 1.0)]


REACH_NEXT_MPC = lambda k: (-40.0, True, 3)  # noqa: E731  four goals in an episode of -40
# The reference runs' shape (episodes 100-199, 5 seeds): MPC chains 16 goals for -11.5, the
# TD3 actor holds its one goal for -1.3.
MEASURED_MPC = lambda k: (-11.5, True, 15)  # noqa: E731


@pytest.mark.parametrize(
    "td3, mpc, verdict",
    [(lambda k: (-6.0, True, 0), REACH_NEXT_MPC, "holds"),  # stable, -6 an episode against -40
     (lambda k: (-6.0, k % 2 == 0, 0), REACH_NEXT_MPC, "fails"),  # succeeds every other episode
     (lambda k: (-50.0, True, 0), REACH_NEXT_MPC, "fails"),  # stable, but -50 is below MPC's -40
     # Per goal MPC would look better (-0.72 against -1.3); the episode return, which Fig. 4a
     # plots, says the TD3 actor.
     (lambda k: (-1.3, True, 0), MEASURED_MPC, "holds")],
)
def test_c6_the_td3_actor_is_stable_and_its_episode_return_beats_mpcs(tmp_path, td3, mpc, verdict):
    def make(run):
        if run.config.params["task"] != "reach-next":
            return None
        shift = jitter(run, 0.5)
        return alternating_episodes(run, lambda k: (td3(k)[0] + shift, *td3(k)[1:]), mpc, mpc_length=20, td3_length=20)

    result = claim_on(tmp_path, "fig4", "C6", make)
    assert result.verdict == verdict, [c.reason for c in result.checks]


def test_c6_needs_the_td3_actors_episodes_100_to_199(tmp_path):
    def make(run):
        if run.config.params["task"] != "reach-next":
            return None
        # 2 warm-up episodes, then 148 and 148: the TD3 actor's own episodes stop short of 199.
        return alternating_episodes(run, lambda k: (-6.0, True, 0), REACH_NEXT_MPC, count=298, mpc_length=20, td3_length=20)

    result = claim_on(tmp_path, "fig4", "C6", make)
    assert result.verdict == "inconclusive" and "5 without a value" in result.checks[0].reason


def flipping(flips):
    return lambda k: (-10.0, bool(k % 2) if flips else True, 0)


@pytest.mark.parametrize("next_flips, others_flip, verdict", [(False, True, "holds"), (True, False, "fails")])
def test_c7_td3_success_varies_more_under_reach_stop_and_break_at_equal_steps(tmp_path, next_flips, others_flip, verdict):
    def make(run):
        task = run.config.params["task"]
        # reach-break ends an MPC episode when the goal is reached: short MPC episodes, so more
        # episodes in the same 40,000 real steps.
        mpc_length = 15 if task == "reach-break" else 100
        flips = next_flips if task == "reach-next" else others_flip
        return alternating_episodes(run, flipping(flips), lambda k: (-10.0, True, 0), count=10**6, mpc_length=mpc_length,
                                    budget_steps=40000)

    result = claim_on(tmp_path, "fig4", "C7", make)
    assert result.verdict == verdict, [c.reason for c in result.checks]
    assert len(result.checks) == 2 and all(c.verdict == verdict for c in result.checks)


# ---------------------------------------------------------------- C12, C13, C14 (fig7)


def final_return_by_label(levels, reward="dense"):
    def make(run):
        if run.config.env.reward != reward:
            return None
        level = levels[run.label] + jitter(run, 0.2)
        return [], [evaluation(0, 0, 0.0, mean_return=-60.0), evaluation(30000, 300, 1.0, mean_return=level)]
    return make


@pytest.mark.parametrize(
    "levels, verdict",
    [({"virtual-td3": -8.4, "real-td3": -8.0, "mpc": -12.0}, "holds"),  # within 10% of real TD3, both beat MPC
     ({"virtual-td3": -10.0, "real-td3": -8.0, "mpc": -12.0}, "fails"),  # 25% worse than real TD3
     ({"virtual-td3": -8.0, "real-td3": -8.0, "mpc": -6.0}, "fails")],  # MPC is best
)
def test_c12_virtual_td3_not_worse_than_real_and_both_beat_mpc(tmp_path, levels, verdict):
    result = claim_on(tmp_path, "fig7", "C12", final_return_by_label(levels))
    assert result.verdict == verdict, [c.reason for c in result.checks]


@pytest.mark.parametrize("mpc_reached, verdict", [(1.0, "holds"), (0.7, "fails")])
def test_c13_reachability_not_final_step_success(tmp_path, mpc_reached, verdict):
    # Final-step success is 0.8 for everyone: only reachability (a goal reached at some step) is 100%.
    def make(run):
        if run.config.env.reward != "dense":
            return None
        reached = mpc_reached if run.label == "mpc" else 1.0
        return [], [evaluation(0, 0, 0.0), evaluation(30000, 300, 0.8, reached=reached, goals=20)]

    result = claim_on(tmp_path, "fig7", "C13", make)
    assert result.verdict == verdict, [c.reason for c in result.checks]


@pytest.mark.parametrize("reached, verdict", [(0.95, "holds"), (0.6, "fails")])
def test_c14_virtual_td3_reaches_90_percent_of_sparse_goals_by_episode_300(tmp_path, reached, verdict):
    def make(run):
        if run.label != "virtual-td3" or run.config.env.reward != "sparse":
            return None
        level = reached + jitter(run, 0.02)
        # Final-step success stays at 0.5: the sparse criterion of section 4.3.4 is "reached at some step".
        return [], [evaluation(0, 0, 0.0), evaluation(15000, 150, 0.4, reached=level - 0.2, goals=100),
                    evaluation(30000, 300, 0.5, reached=level, goals=100)]

    result = claim_on(tmp_path, "fig7", "C14", make)
    assert result.verdict == verdict, [c.reason for c in result.checks]
