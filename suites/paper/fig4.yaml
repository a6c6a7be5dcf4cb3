# Fig. 4 (section 4.3.1): Alg. 2's MPC episodes under the three task settings.
# Each run alternates an MPC-actor episode and a TD3-actor episode; the /episodes channel's
# `actor` field separates the MPC actor's reward curve from the TD3 actor's.
# The budget is in real steps, the same for every task setting: a reach-break MPC episode
# ends when it reaches the goal, so an episode budget would give reach-break rows fewer
# real steps (and so less data for T_phi and TD3). Of 40,000 real steps, the first 200 are
# Alg. 2's random warm-up (2 episodes, `warmup_steps`); the rest are 199 while-iterations of
# 100 + 100 steps under reach-stop and reach-next: each actor gets 199 episodes of its own
# (reach-break's TD3 actor gets more), so "stable after 100 episodes" is read off the TD3
# actor's own episodes 100-199.
name: fig4
description: >
  MB-MF (Alg. 2 as written: literal virtual transitions, T_phi refit once per iteration)
  task settings reach-break / reach-stop / reach-next, dense reward, 100-step episodes,
  the same real-step budget for every setting (at least 199 episodes per actor).
algorithms:
  - name: mbmf-mpc
    label: mbmf
    params: {experience: both, virtual_updates: 2}
    axes:
      task: [reach-break, reach-stop, reach-next]
env:
  reward: dense
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {steps: 40000}
evaluation: {every: 2000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {steps: 800}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {steps: 40000}, evaluation: {every: 2000, episodes: 20}}
  # The pre-registered confirmation: C6 at 9 seeds (the floor at Holm's 0.05/14). The whole
  # 40,000 steps: C6 reads the TD3 actor's episodes 100-199, training episodes, not
  # evaluations. C7 is unpowered within the cap (the pilot asks for more than 20 seeds per
  # side) and its reach-stop and reach-break rows are not run here, within the profile's time.
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13]
    budget: {steps: 40000}
    evaluation: {every: 4000, episodes: 20}
    exclude: [{params.task: reach-stop}, {params.task: reach-break}]

figures:
  - id: fig4
    title: "Fig. 4: task settings of the MPC episodes - training episode return per actor"
    caption: >
      Alg. 2 alternates an MPC-actor episode and a TD3-actor episode; each curve is one
      actor's own episodes (the x axis counts that actor's episodes; moving average of 5),
      mean over seeds with a 95% bootstrap interval. (a) reach-next; (b) reach-stop and
      reach-break. Every setting has the same real-step budget, so reach-break's TD3 actor
      has more episodes of its own.
    x: episodes
    y: return
    smooth: 5
    panels:
      - title: "(a) reach-next"
        curves:
          - {label: TD3 actor, actor: td3, select: {label: mbmf, params.task: reach-next}}
          - {label: MPC actor, actor: mpc, select: {label: mbmf, params.task: reach-next}}
      - title: "(b) reach-stop and reach-break"
        curves:
          - {label: "TD3 actor, reach-stop", actor: td3, select: {label: mbmf, params.task: reach-stop}}
          - {label: "TD3 actor, reach-break", actor: td3, select: {label: mbmf, params.task: reach-break}}
          - {label: "MPC actor, reach-stop", actor: mpc, select: {label: mbmf, params.task: reach-stop}}
  - id: fig4-success
    title: "Fig. 4 (success): the TD3 policy's evaluation success per task setting"
    x: episodes
    y: eval_success
    panels:
      - title: "task settings"
        curves:
          - {label: reach-next, select: {label: mbmf, params.task: reach-next}}
          - {label: reach-stop, select: {label: mbmf, params.task: reach-stop}}
          - {label: reach-break, select: {label: mbmf, params.task: reach-break}}
claims:
  - id: C6
    section: "4.3.1, Fig. 4a"
    text: With reach-next, the TD3 actor's reward is stable after 100 episodes and higher than the MPC actor's.
    figure: fig4
    rationale: >
      Both halves of the sentence over the TD3 actor's own episodes 100-199 ("after 100
      episodes"): its episode success varies little (spread at most 0.3) and its episode return,
      the quantity Fig. 4a plots, is above the MPC actor's in the same runs (paired by seed).
    setup_differences:
      - "the paper gives no MPC horizon, sample count, T_phi size or refit length: the project's defaults (README, Fidelity)"
      - "every task setting gets the same 40,000 real steps, where the paper counts episodes"
    caveats:
      - "a reach-next MPC episode chains goals (a new one each time one is reached), so its return adds up several approaches where the TD3 actor's adds up one approach and its holding: 'higher' is the paper's comparison of episode returns (Fig. 4a), which this setup tilts towards the TD3 actor; per goal tilts the other way (the holding counts against the TD3 actor's one goal)"
    checks:
      - metric: {name: episode_spread, quantity: success, window: [100, 199], actor: td3}
        select: {label: mbmf, params.task: reach-next}
        at_most: 0.3
        primary: true
      - metric: {name: episode_return, window: [100, 199], actor: td3}
        worse_metric: {name: episode_return, window: [100, 199], actor: mpc}
        better: {label: mbmf, params.task: reach-next}
        worse: {label: mbmf, params.task: reach-next}
        primary: true
  - id: C7
    section: "4.3.1, Fig. 4b"
    text: With reach-stop and reach-break, the TD3 actor's reward is unstable (larger episode-to-episode variation than with reach-next).
    figure: fig4
    rationale: >
      "Fluctuating ups and downs in obtaining rewards" is the TD3 actor's reward from one of its
      episodes to the next while it learns: the standard deviation of episode-to-episode changes of
      its distance-normalised return (return over the initial grip-goal distance, so a far goal
      does not read as a fluctuation) over its own episodes 1-100, larger under reach-stop and under
      reach-break than under reach-next (paired by seed). Converged final-step success (the pilot's
      encoding, secondary here) is 0 on most seeds: it has no headroom.
    setup_differences:
      - "the paper gives no MPC horizon, sample count, T_phi size or refit length: the project's defaults (README, Fidelity)"
      - "every task setting gets the same 40,000 real steps, where the paper counts episodes"
    checks:
      - {metric: {name: normalised_return_variability, actor: td3, window: [1, 100]}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-stop}, primary: true}
      - {metric: {name: normalised_return_variability, actor: td3, window: [1, 100]}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-break}, primary: true}
      - {metric: {name: success_variability, actor: td3, window: [20000, 40000], window_unit: steps}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-stop}}
      - {metric: {name: success_variability, actor: td3, window: [20000, 40000], window_unit: steps}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-break}}
