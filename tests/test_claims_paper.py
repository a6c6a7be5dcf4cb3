"""The claims as the suite files declare them (their primary endpoints), on synthetic logs in
both directions: data that says what the paper says makes the claim hold, data that
contradicts it on every seed makes it fail.

Each claim is evaluated alone (a family of one). Five seeds leaning one way give the exact
test's smallest one-sided p, 1/32; a claim fails when a primary check's p_fails times the
number of primary checks (Bonferroni) is at most 0.05, so an endpoint of two or three checks
cannot fail at five seeds (2/32, 3/32): those fail cases run the suite's claims on six seeds
(2/64, 3/64), and `test_at_five_seeds_a_three_check_endpoint_cannot_fail` pins the floor."""

import itertools
from pathlib import Path

import numpy as np
import pytest
import yaml

from reachbench.core.suite import SuiteRun, load_suite
from reachbench.reports.claims import ClaimResult, evaluate_claim
from reachbench.reports.data import SuiteData
from reachbench.reports.report_spec import load_declarations
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_suite_logs

SUITES = Path(__file__).resolve().parent.parent / "suites"
PAPER = SUITES / "paper"
SIX_SEEDS = [0, 1, 2, 3, 4, 5]
_dirs = itertools.count()


def suite_path(suite_name: str) -> Path:
    return SUITES / f"{suite_name}.yaml" if (SUITES / f"{suite_name}.yaml").exists() else PAPER / f"{suite_name}.yaml"


def load(tmp_path, suite_name, profile=None, seeds=None):
    """The suite file under `profile`, as it is or with its seeds (and the profile's) replaced;
    its claims unchanged."""
    path = suite_path(suite_name)
    if seeds is not None:
        raw = yaml.safe_load(path.read_text())
        raw["seeds"] = list(seeds)
        if profile is not None:
            raw["profiles"][profile]["seeds"] = list(seeds)
        path = tmp_path / f"{suite_name}-{len(seeds)}-seeds" / path.name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return load_suite(path, profile)


def claim_on(tmp_path, suite_name, claim_id, make, profile=None, seeds=None) -> ClaimResult:
    """Evaluate the suite file's own claim `claim_id` on logs that `make` writes for its runs."""
    suite = load(tmp_path, suite_name, profile, seeds)
    claim = next(c for c in load_declarations(suite).claims if c.id == claim_id)
    results = tmp_path / f"results-{suite_name}-{claim_id}-{next(_dirs)}"
    write_suite_logs(suite, results, make)
    return evaluate_claim(claim, SuiteData(suite, ResultStore(results)))


def reasons(result: ClaimResult) -> list[str]:
    return [c.reason for c in result.checks]


def primary_verdicts(result: ClaimResult) -> list[str]:
    return [c.verdict for c in result.primary]


def whole_run(result: ClaimResult, primary: int):
    """The secondary check of the same two sides as the `primary`-th primary check, over the
    whole run (no window)."""
    of = result.claim.checks[result.claim.primary_checks()[primary]]
    return next(
        c
        for c, spec in zip(result.checks, result.claim.checks)
        if not spec.primary and spec.metric.window is None and (spec.better, spec.worse) == (of.better, of.worse)
    )


def jitter_of(seed: int, scale: float) -> float:
    return scale * (seed - 2) / 2  # -scale..scale over seeds 0-4, mean 0


def jitter(run: SuiteRun, scale: float) -> float:
    return jitter_of(run.config.seed, scale)


def chained(records):
    """Give episodes of mixed lengths consecutive real-step spans."""
    step = 0
    for record in records:
        record["start_step"], step = step, step + record["length"]
        record["end_step"] = step
    return records


# ---------------------------------------------------------------- C2, C4 (fig2)


def floor_returns(run, leaves_at=None, count=300):
    """Sparse training episodes of 100 steps at the floor (-100, a little per-seed noise), or
    leaving it for -20 from episode `leaves_at` (1-based) on."""
    records = [
        episode(i, "td3", -20.0 if leaves_at and i + 1 >= leaves_at else -100.0 + jitter(run, 1.0), False, length=100, points=2)
        for i in range(count)
    ]
    return records, [evaluation(0, 0, 0.0), evaluation(100 * count, count, 0.0)]


@pytest.mark.slow
@pytest.mark.parametrize("td3_leaves_at, verdict", [(None, "holds"), (150, "fails")])
def test_c2_sparse_without_her_stays_at_the_floor_over_episodes_1_to_200(tmp_path, td3_leaves_at, verdict):
    def make(run):
        if run.label not in ("ddpg", "td3") or run.config.env.reward != "sparse":
            return None
        return floor_returns(run, td3_leaves_at if run.label == "td3" else None)

    result = claim_on(tmp_path, "fig2", "C2", make, seeds=SIX_SEEDS if verdict == "fails" else None)
    assert result.verdict == verdict, reasons(result)
    assert [c.primary for c in result.checks] == [True, True, False, False]
    if verdict == "holds":
        assert [c.verdict for c in result.checks] == ["holds"] * 4
        assert result.checks[0].estimate.estimate == pytest.approx(-100.0)
    else:
        # TD3 leaves the floor at episode 150: its mean over 1-200 is (149 x -100 + 51 x -20) / 200
        # (plus the seeds' noise on the floor), above -90.
        floor = -100 + np.mean([jitter_of(seed, 1.0) for seed in SIX_SEEDS])
        assert result.checks[1].estimate.estimate == pytest.approx((149 * floor + 51 * -20) / 200)
        assert primary_verdicts(result) == ["holds", "fails"] and result.p_fails == pytest.approx(2 / 64)


def reaching_90_at(step, every=1000, last=30000):
    return [evaluation(s, s // 100, 1.0 if s >= step else 0.3) for s in range(0, last + 1, every)]


def c4_make(td3_at, ddpg_at):
    """TD3 + HER and DDPG + HER reaching 90% at these steps (one per seed; None: never)."""

    def make(run):
        if run.label not in ("td3-her", "ddpg-her"):
            return None
        at = (td3_at if run.label == "td3-her" else ddpg_at)[run.config.seed]
        return [], reaching_90_at(99999 if at is None else at)

    return make


def shifted(base, spread=1):
    """`base` shifted by -1000..1000 steps over seeds 0-4 (the same shift on both sides)."""
    return [base + 1000 * round(spread * (seed - 2) / 2) for seed in range(5)]


@pytest.mark.slow
@pytest.mark.parametrize("td3_at, ddpg_at, verdict", [(3000, 6000, "holds"), (5000, 6000, "fails")])
def test_c4_td3_her_needs_at_most_two_thirds_of_ddpg_hers_steps(tmp_path, td3_at, ddpg_at, verdict):
    result = claim_on(tmp_path, "fig2", "C4", c4_make(shifted(td3_at), shifted(ddpg_at)))
    check = result.checks[0]
    assert result.verdict == verdict, check.reason
    assert check.paired and (check.p_holds if verdict == "holds" else check.p_fails) == pytest.approx(1 / 32)
    # Faster is not enough: 5000 against 6000 is faster on every seed, but not "much" (ratio 0.83 > 2/3).
    assert check.estimate.high < 0 and check.estimate.estimate == pytest.approx(td3_at - ddpg_at)


@pytest.mark.slow
@pytest.mark.parametrize("td3_at, verdict", [(3000, "holds"), (25000, "fails")])
def test_c4_decides_with_every_ddpg_seed_censored(tmp_path, td3_at, verdict):
    # DDPG + HER never gets to 90% in its 30,000 steps: every seed sits at the horizon, 31,000
    # (budget + one evaluation period), and 2/3 of that is 20,667. TD3 + HER at 25,000 is slower
    # than that on every seed, so "much faster" fails; at 3,000 it holds.
    result = claim_on(tmp_path, "fig2", "C4", c4_make(shifted(td3_at), [None] * 5))
    check = result.checks[0]
    assert result.verdict == verdict, check.reason
    assert "worse: 5 of 5 censored at 31000" in check.reason
    np.testing.assert_allclose(check.differences, 0.6667 * 31000 - np.array(shifted(td3_at)))
    assert (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32)


@pytest.mark.slow
def test_c4_with_some_ddpg_seeds_censored_counts_them_at_the_horizon(tmp_path):
    # DDPG + HER reaches 90% at 6000 on three seeds and never on two (31,000): TD3 + HER at
    # 3000 is within 2/3 of either, so every seed leans holds.
    result = claim_on(tmp_path, "fig2", "C4", c4_make([3000] * 5, [6000, 6000, 6000, None, None]))
    check = result.checks[0]
    assert result.verdict == "holds" and check.lean_holds == 5
    assert "worse: 2 of 5 censored at 31000" in check.reason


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


@pytest.mark.slow
@pytest.mark.parametrize(
    "td3, mpc, verdict, failing",
    [
        (lambda k: (-6.0, True, 0), REACH_NEXT_MPC, "holds", None),  # stable, -6 an episode against -40
        (lambda k: (-6.0, k % 2 == 0, 0), REACH_NEXT_MPC, "fails", 0),  # succeeds every other episode
        (lambda k: (-50.0, True, 0), REACH_NEXT_MPC, "fails", 1),  # stable, but -50 is below MPC's -40
        # Per goal MPC would look better (-0.72 against -1.3); the episode return, which Fig. 4a
        # plots, says the TD3 actor.
        (lambda k: (-1.3, True, 0), MEASURED_MPC, "holds", None),
    ],
)
def test_c6_the_td3_actor_is_stable_and_its_episode_return_beats_mpcs(tmp_path, td3, mpc, verdict, failing):
    def make(run):
        if run.config.params["task"] != "reach-next":
            return None
        shift = jitter(run, 0.5)
        return alternating_episodes(run, lambda k: (td3(k)[0] + shift, *td3(k)[1:]), mpc, mpc_length=20, td3_length=20)

    # Two primary checks: a fail needs six seeds (2 x 1/64), a hold five (1/32 each).
    result = claim_on(tmp_path, "fig4", "C6", make, seeds=SIX_SEEDS if verdict == "fails" else None)
    assert result.verdict == verdict, reasons(result)
    if verdict == "holds":
        assert primary_verdicts(result) == ["holds", "holds"] and result.p_holds == pytest.approx(1 / 32)
    else:
        # One check contradicted on every seed is enough; the other may hold.
        assert result.checks[failing].verdict == "fails" and result.checks[failing].lean_fails == 6
        assert result.deciding_check() is result.checks[failing]
        assert result.p_fails == pytest.approx(2 / 64)


@pytest.mark.slow
def test_c6_needs_the_td3_actors_episodes_100_to_199(tmp_path):
    def make(run):
        if run.config.params["task"] != "reach-next":
            return None
        # 2 warm-up episodes, then 148 and 148: the TD3 actor's own episodes stop short of 199.
        return alternating_episodes(run, lambda k: (-6.0, True, 0), REACH_NEXT_MPC, count=298, mpc_length=20, td3_length=20)

    result = claim_on(tmp_path, "fig4", "C6", make)
    assert result.verdict == "inconclusive" and "5 without a value" in result.checks[0].reason


def fluctuating(fluctuates):
    """A TD3 actor whose return (and final-step success) swings from one episode to the next,
    or holds steady; goals all 0.1 from the grip, so the normalised return swings alike."""
    return lambda k: (-10.0 - 20.0 * (k % 2), bool(k % 2), 0) if fluctuates else (-10.0, True, 0)


def c7_make(next_fluctuates, others_fluctuate):
    def make(run):
        task = run.config.params["task"]
        # reach-break ends an MPC episode when the goal is reached: short MPC episodes, so more
        # episodes in the same 40,000 real steps.
        mpc_length = 15 if task == "reach-break" else 100
        swings = next_fluctuates if task == "reach-next" else others_fluctuate
        return alternating_episodes(
            run, fluctuating(swings), lambda k: (-10.0, True, 0), count=10**6, mpc_length=mpc_length, budget_steps=40000
        )

    return make


@pytest.mark.slow
@pytest.mark.parametrize("next_fluctuates, others_fluctuate, verdict", [(False, True, "holds"), (True, False, "fails")])
def test_c7_td3_normalised_return_varies_more_under_reach_stop_and_break(tmp_path, next_fluctuates, others_fluctuate, verdict):
    result = claim_on(
        tmp_path, "fig4", "C7", c7_make(next_fluctuates, others_fluctuate), seeds=SIX_SEEDS if verdict == "fails" else None
    )
    assert result.verdict == verdict, reasons(result)
    assert [c.primary for c in result.checks] == [True, True, False, False]
    # The primary endpoint: over the TD3 actor's episodes 1-100, the std of changes of return / 0.1
    # (-100 and -300 in turn: 200) against 0, on every seed; the secondary success variability
    # at equal real steps agrees.
    assert all(c.verdict == verdict for c in result.checks)
    for check in result.primary:
        np.testing.assert_allclose(
            check.differences, 200.0 if verdict == "holds" else -200.0, rtol=1e-3
        )  # distances rounded to 10 um
    assert (result.p_holds, result.p_fails) == (
        (pytest.approx(1 / 32), 1.0) if verdict == "holds" else (1.0, pytest.approx(2 / 64))
    )


@pytest.mark.slow
def test_c7_reads_the_td3_actors_first_100_episodes(tmp_path):
    # The TD3 actor fluctuates under reach-stop and reach-break only after its 100th episode:
    # the primary endpoint sees no difference (leans neither way), so the claim does not hold.
    def make(run):
        swings = run.config.params["task"] != "reach-next"
        td3 = lambda k: fluctuating(swings and k > 100)(k)  # noqa: E731
        mpc_length = 15 if run.config.params["task"] == "reach-break" else 100
        return alternating_episodes(run, td3, lambda k: (-10.0, True, 0), count=10**6, mpc_length=mpc_length, budget_steps=40000)

    result = claim_on(tmp_path, "fig4", "C7", make)
    assert result.verdict == "inconclusive" and result.lean == "neither"
    assert [c.verdict for c in result.checks] == ["inconclusive", "inconclusive", "holds", "holds"]


# ---------------------------------------------------------------- C12, C13, C14 (fig7)


def final_return_by_label(levels, reward="dense"):
    def make(run):
        if run.config.env.reward != reward:
            return None
        level = levels[run.label] + jitter(run, 0.2)
        return [], [evaluation(0, 0, 0.0, mean_return=-60.0), evaluation(30000, 300, 1.0, mean_return=level)]

    return make


@pytest.mark.slow
@pytest.mark.parametrize(
    "levels, verdict, failing",
    [
        ({"virtual-td3": -8.4, "real-td3": -8.0, "mpc": -12.0}, "holds", []),  # within 10% of real TD3, both beat MPC
        ({"virtual-td3": -10.0, "real-td3": -8.0, "mpc": -12.0}, "fails", [0]),  # 25% worse than real TD3
        ({"virtual-td3": -8.0, "real-td3": -8.0, "mpc": -6.0}, "fails", [1, 2]),
    ],  # MPC is best
)
def test_c12_virtual_td3_not_worse_than_real_and_both_beat_mpc(tmp_path, levels, verdict, failing):
    # Three primary checks: a fail needs six seeds (3 x 1/64 = 0.047).
    result = claim_on(tmp_path, "fig7", "C12", final_return_by_label(levels), seeds=SIX_SEEDS if failing else None)
    assert result.verdict == verdict, reasons(result)
    assert [k for k, c in enumerate(result.checks) if c.verdict == "fails"] == failing
    assert (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32 if verdict == "holds" else 3 / 64)
    # The non-inferiority margin is 10% of real TD3's distance from the best return (0).
    real = [levels["real-td3"] + 0.1 * (seed - 2) for seed in (SIX_SEEDS if failing else range(5))]
    assert f"margin {0.1 * abs(np.mean(real)):.3g};" in result.checks[0].reason


@pytest.mark.slow
def test_at_five_seeds_a_three_check_endpoint_cannot_fail(tmp_path):
    # Virtual TD3 25% worse than real TD3 on every one of the suite's five seeds: that check fails
    # on its own (p 1/32), but the claim fails only if 3 x 1/32 <= 0.05. It stays inconclusive,
    # leaning fails, on the suite's own seeds.
    levels = {"virtual-td3": -10.0, "real-td3": -8.0, "mpc": -12.0}
    result = claim_on(tmp_path, "fig7", "C12", final_return_by_label(levels))
    assert result.checks[0].verdict == "fails" and result.checks[0].p_fails == pytest.approx(1 / 32)
    assert result.verdict == "inconclusive" and result.lean == "fails"
    assert result.p_fails == pytest.approx(3 / 32)


@pytest.mark.slow
@pytest.mark.parametrize("mpc_reached, verdict", [(1.0, "holds"), (0.7, "fails")])
def test_c13_reachability_not_final_step_success(tmp_path, mpc_reached, verdict):
    # Final-step success is 0.8 for everyone: only reachability (a goal reached at some step) is 100%.
    def make(run):
        if run.config.env.reward != "dense":
            return None
        reached = mpc_reached if run.label == "mpc" else 1.0
        return [], [evaluation(0, 0, 0.0), evaluation(30000, 300, 0.8, reached=reached, goals=20)]

    result = claim_on(tmp_path, "fig7", "C13", make, seeds=SIX_SEEDS if verdict == "fails" else None)
    assert result.verdict == verdict, reasons(result)
    assert primary_verdicts(result) == (["holds"] * 3 if verdict == "holds" else ["holds", "holds", "fails"])


@pytest.mark.slow
@pytest.mark.parametrize("reached, verdict", [(0.95, "holds"), (0.6, "fails")])
def test_c14_virtual_td3_reaches_90_percent_of_sparse_goals_by_episode_300(tmp_path, reached, verdict):
    def make(run):
        if run.label != "virtual-td3" or run.config.env.reward != "sparse":
            return None
        level = reached + jitter(run, 0.02)
        # Final-step success stays at 0.5: the sparse criterion of section 4.3.4 is "reached at some step".
        return [], [
            evaluation(0, 0, 0.0),
            evaluation(15000, 150, 0.4, reached=level - 0.2, goals=100),
            evaluation(30000, 300, 0.5, reached=level, goals=100),
        ]

    result = claim_on(tmp_path, "fig7", "C14", make)
    assert result.verdict == verdict, [c.reason for c in result.checks]


# ---------------------------------------------------------------- C8, C9 (fig5)


def ramp(at, late=1.0, late_from=None):
    """Evaluation success rising linearly from 0 at step 0 to 1 at `at` (then 1), and `late`
    from step `late_from` on."""

    def success(step):
        if late_from is not None and step >= late_from:
            return late
        return min(1.0, step / at)

    return success


def from_step(start, at):
    """Success 0 until `start`, then rising linearly to 1 at `at`."""
    return lambda step: min(1.0, max(0.0, (step - start) / (at - start)))


def curves(choose, every=2000, last=40000):
    """A maker giving each run the evaluation curve `choose(run)` (None: no log), every `every` steps."""

    def make(run):
        success = choose(run)
        if success is None:
            return None
        steps = range(0, last + 1, every)
        return [], [evaluation(s, s // 100, success(s), goals=1000) for s in steps]

    return make


def area(success, window, every=2000, last=40000):
    """The mean height over `window` of the curve `curves` writes (evaluated every `every` steps,
    rates of 1000 goals, linear in between), on a fine grid: what an area check should read."""
    steps = np.arange(0, last + 1, every)
    rates = np.round([1000 * success(s) for s in steps]) / 1000
    grid = np.linspace(window[0], window[1], 100_001)
    return float(np.trapezoid(np.interp(grid, steps, rates), grid) / (window[1] - window[0]))


def window_of(result: ClaimResult, primary: int) -> tuple[int, int]:
    """The window of the claim's `primary`-th primary check, as its suite declares it."""
    return result.claim.checks[result.claim.primary_checks()[primary]].metric.window


def by_experience(**arms):
    return curves(lambda run: arms[run.config.params["experience"]])


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c8_both_experiences_beat_either_alone_over_the_learning_phase(tmp_path, verdict):
    # Reaching 1.0 at 4000, 8000 and 12,000 steps (over 0-10,000 steps: areas 0.8, 0.6, 0.42).
    # "Both" drops to 0.8 from step 20,000 on: the whole run's area (secondary) then favours
    # TD3-only, so only the early window says "both".
    fast, middle, slow = ramp(4000, late=0.8, late_from=20000), ramp(8000), ramp(12000)
    arms = dict(both=fast, td3=middle, mpc=slow) if verdict == "holds" else dict(both=slow, td3=middle, mpc=fast)
    result = claim_on(
        tmp_path, "fig5", "C8", by_experience(**arms), profile="paper", seeds=SIX_SEEDS if verdict == "fails" else None
    )
    assert result.verdict == verdict, reasons(result)
    assert primary_verdicts(result) == [verdict, verdict]
    window = window_of(result, 0)
    assert window[1] < 20000  # the data is made for a window that ends before "both" drops
    assert result.primary[0].estimate.estimate == pytest.approx(area(arms["both"], window) - area(arms["mpc"], window), abs=1e-6)
    assert result.primary[1].estimate.estimate == pytest.approx(area(arms["both"], window) - area(arms["td3"], window), abs=1e-6)
    if verdict == "holds":
        assert result.p_holds == pytest.approx(1 / 32)
        assert whole_run(result, 1).verdict == "fails"  # secondary: the whole run's area, where TD3-only ends higher
    else:
        assert result.p_fails == pytest.approx(2 / 64)


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c9_td3_experience_alone_beats_mpc_experience_alone(tmp_path, verdict):
    fast, slow = ramp(4000), ramp(12000)
    arms = dict(td3=fast, mpc=slow) if verdict == "holds" else dict(td3=slow, mpc=fast)
    result = claim_on(tmp_path, "fig5", "C9", by_experience(both=fast, **arms), profile="paper")
    assert result.verdict == verdict, reasons(result)
    assert result.primary[0].paired and (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32)
    window = window_of(result, 0)
    assert result.primary[0].estimate.estimate == pytest.approx(area(arms["td3"], window) - area(arms["mpc"], window), abs=1e-6)


# ---------------------------------------------------------------- C10, C11, C11b (fig6)


def fig6_arms(arms, others=ramp(8000)):  # noqa: B008  (read, never changed)
    """A maker for fig6: `arms[(label or experience, reward)]` is each row's curve; rows it does
    not name (the claim's secondary comparisons) get `others`, so no run of a claim is missing."""

    def choose(run):
        row = run.config.params.get("experience", run.label)
        return arms.get((row, run.config.env.reward), others)

    return curves(choose)


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c10_dense_trains_better_than_sparse_over_the_learning_phase(tmp_path, verdict):
    # Dense reaches 1.0 at 4000-8000, sparse at 8000-12000 (the pilot's shape); to fail, sparse is
    # the faster under experience=td3 on every seed.
    arms = {
        ("both", "dense"): ramp(4000),
        ("both", "sparse"): ramp(10000),
        ("td3", "dense"): ramp(6000),
        ("td3", "sparse"): ramp(12000),
    }
    if verdict == "fails":
        arms[("td3", "dense")], arms[("td3", "sparse")] = arms[("td3", "sparse")], arms[("td3", "dense")]
    result = claim_on(tmp_path, "fig6", "C10", fig6_arms(arms), profile="paper", seeds=SIX_SEEDS if verdict == "fails" else None)
    assert result.verdict == verdict, reasons(result)
    assert primary_verdicts(result) == (["holds", "holds"] if verdict == "holds" else ["holds", "fails"])
    for k, row in enumerate(("both", "td3")):
        window = window_of(result, k)
        expected = area(arms[(row, "dense")], window) - area(arms[(row, "sparse")], window)
        assert result.primary[k].estimate.estimate == pytest.approx(expected, abs=1e-6)


def c11_arms(worse_row, holds):
    """Dense: "with" learns faster but falls to 0.6 from step 12,000 on, so an early window says
    it is better and the whole run that "without" is. Sparse: neither learns before step 10,000,
    so only a window reaching beyond it tells "with" (1 at 14,000) from "without" (1 at 20,000)."""
    with_dense, without_dense = ramp(4000, late=0.6, late_from=12000), ramp(8000)
    with_sparse, without_sparse = from_step(10000, 14000), from_step(10000, 20000)
    if not holds:
        with_dense, without_dense, with_sparse, without_sparse = without_dense, with_dense, without_sparse, with_sparse
    return {
        ("both", "dense"): with_dense,
        (worse_row, "dense"): without_dense,
        ("both", "sparse"): with_sparse,
        (worse_row, "sparse"): without_sparse,
    }


@pytest.mark.slow
@pytest.mark.parametrize("claim_id, worse_row", [("C11", "td3"), ("C11b", "td3-model-free")])
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c11_with_mpc_experience_beats_without_on_each_rewards_window(tmp_path, claim_id, worse_row, verdict):
    arms = c11_arms(worse_row, verdict == "holds")
    result = claim_on(
        tmp_path, "fig6", claim_id, fig6_arms(arms), profile="paper", seeds=SIX_SEEDS if verdict == "fails" else None
    )
    # The data is made for a dense window ending by 12,000 steps and a sparse one beyond 10,000.
    (_, dense_end), (_, sparse_end) = window_of(result, 0), window_of(result, 1)
    assert dense_end <= 12000 and sparse_end > 10000
    assert result.verdict == verdict, reasons(result)
    assert primary_verdicts(result) == [verdict, verdict]
    for k, reward in enumerate(("dense", "sparse")):
        window = window_of(result, k)
        expected = area(arms[("both", reward)], window) - area(arms[(worse_row, reward)], window)
        assert result.primary[k].estimate.estimate == pytest.approx(expected, abs=1e-6)
        assert np.sign(expected) == (1 if verdict == "holds" else -1)
    # The whole run's dense area (secondary) says the opposite: the window decides.
    assert whole_run(result, 0).verdict == ("fails" if verdict == "holds" else "holds")
    assert result.claim.family_name == ("paper" if claim_id == "C11" else "project")


# ---------------------------------------------------------------- C16b (fig8)


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c16b_alg3s_td3_learns_faster_than_alg2s_over_the_learning_phase(tmp_path, verdict):
    fast, slow = ramp(1000), ramp(2500)
    arms = {"mppi": fast, "mbmf-mpc": slow} if verdict == "holds" else {"mppi": slow, "mbmf-mpc": fast}
    # fig8 runs three seeds by default (smallest p 1/8): its paper profile runs five, every 250 steps.
    result = claim_on(
        tmp_path, "fig8", "C16b", curves(lambda run: arms.get(run.label, slow), every=250, last=3000), profile="paper"
    )
    assert result.verdict == verdict, reasons(result)
    # Over the whole 3000 steps: 1 at 1000 gives (500 + 2000) / 3000, 1 at 2500 (1250 + 500) / 3000.
    window = window_of(result, 0)
    expected = area(arms["mppi"], window, every=250, last=3000) - area(arms["mbmf-mpc"], window, every=250, last=3000)
    assert result.primary[0].estimate.estimate == pytest.approx(expected, abs=1e-6)
    assert (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32)
    steps = next(c for c, spec in zip(result.checks, result.claim.checks) if spec.metric.name == "steps_to_success")
    assert not steps.primary and steps.verdict == verdict  # real steps to 90%, secondary, agree
    assert result.claim.family_name == "proposals"


# ---------------------------------------------------------------- C15, C16a (fig8-planners)


def planner_returns(levels):
    """Final evaluation return per run: `levels[label]` is (return at samples <= 16, return at 64
    and more); final-step success 1 from 64 samples on, 0.5 below, for every planner."""

    def make(run):
        if run.label not in levels:
            return None
        small, large = levels[run.label]
        samples = run.config.params["samples"]
        ret = (small if samples <= 16 else large) + jitter(run, 1.0)
        success = 1.0 if samples >= 64 else 0.5
        return [], [evaluation(0, 0, 0.0, mean_return=-50.0, goals=100), evaluation(2000, 0, success, mean_return=ret, goals=100)]

    return make


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c15_mppi_plans_better_than_random_shooting_at_1_to_16_samples(tmp_path, verdict):
    # Random shooting is far better from 64 samples on (0 against -20): over the whole sweep its
    # mean is higher, so only a mean over samples 1-16 says MPPI plans better there.
    levels = {"mppi-zero-prior": (-30.0, -20.0), "random-shooting": (-35.0, 0.0), "mppi-td3-prior": (-25.0, -20.0)}
    if verdict == "fails":
        levels["random-shooting"] = (-25.0, 0.0)
    result = claim_on(tmp_path, "fig8-planners", "C15", planner_returns(levels), profile="paper")
    assert result.verdict == verdict, reasons(result)
    primary, to_reach = result.checks
    assert primary.paired and primary.seeds == {"better": 5, "worse": 5}
    assert primary.estimate.estimate == pytest.approx(5.0 if verdict == "holds" else -5.0)
    # Secondary: both reach 90% final-step success at 64 samples on every seed: a tie.
    assert to_reach.lean == "neither" and to_reach.estimate.estimate == 0


@pytest.mark.slow
@pytest.mark.parametrize("verdict", ["holds", "fails"])
def test_c16a_the_td3_prior_beats_the_zero_prior_at_1_to_16_samples(tmp_path, verdict):
    prior = -25.0 if verdict == "holds" else -35.0
    levels = {"mppi-zero-prior": (-30.0, -20.0), "random-shooting": (-35.0, -20.0), "mppi-td3-prior": (prior, -40.0)}
    result = claim_on(tmp_path, "fig8-planners", "C16a", planner_returns(levels), profile="paper")
    assert result.verdict == verdict, reasons(result)
    assert result.checks[0].estimate.estimate == pytest.approx(prior + 30.0)
    assert (result.p_holds if verdict == "holds" else result.p_fails) == pytest.approx(1 / 32)
    assert [c.primary for c in result.checks] == [True, False, False]


# ---------------------------------------------------------------- B1 (baselines)


@pytest.mark.slow
@pytest.mark.parametrize("reached, verdict", [(True, "holds"), (False, "fails")])
def test_b1_td3_and_ddpg_with_her_reach_90_percent_within_the_budget(tmp_path, reached, verdict):
    # Scored per seed: reached 90% within 10,000 steps or not, at least half the seeds. Every seed
    # reaching it holds at five seeds (1/32); none reaching it fails, with two primary checks, at six.
    def make(run):
        if run.label not in ("td3-her", "ddpg-her"):
            return None
        at = 4000 + 500 * run.config.seed if reached else 99999
        return [], [evaluation(s, s // 50, 0.95 if s >= at else 0.5) for s in range(0, 10001, 500)]

    result = claim_on(
        tmp_path, "baselines", "B1", make, profile="paper" if reached else None, seeds=None if reached else SIX_SEEDS
    )
    assert result.verdict == verdict, reasons(result)
    seeds = 5 if reached else 6
    for check in result.primary:
        assert check.estimate.estimate == (1.0 if reached else 0.0) and check.seeds == {"select": seeds}
        assert check.lean_holds == (seeds if reached else 0) and check.lean_fails == (0 if reached else seeds)
    assert (result.p_holds if reached else result.p_fails) == pytest.approx(1 / 32 if reached else 2 / 64)
    # Secondary: mean restricted steps to 90% (a censored seed at 10,500) at most 10,000.
    assert [c.verdict for c in result.checks[2:]] == [verdict, verdict]
