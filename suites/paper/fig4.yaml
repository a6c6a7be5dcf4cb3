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
    setup_differences:
      - "the paper gives no MPC horizon, sample count, T_phi size or refit length: the project's defaults (README, Fidelity)"
      - "every task setting gets the same 40,000 real steps, where the paper counts episodes"
    caveats:
      - "a reach-next MPC episode chains goals (a new one each time one is reached), so its return adds up several approaches where the TD3 actor's adds up one approach and its holding: 'higher' is the paper's comparison of episode returns (Fig. 4a), which this setup tilts towards the TD3 actor; per goal tilts the other way (the holding counts against the TD3 actor's one goal)"
    checks:
      # Stable after 100 episodes: over the TD3 actor's own episodes 100-199 (the figure's x),
      # its final-step success varies little (std over those episodes at most 0.3).
      - metric: {name: episode_spread, quantity: success, window: [100, 199], actor: td3}
        select: {label: mbmf, params.task: reach-next}
        at_most: 0.3
      # Higher: the episode return, the quantity Fig. 4a plots for both actors. A reach-next
      # MPC episode chains goals (about 16 in our runs), so its return adds up 16 approaches
      # where the TD3 actor's adds up one approach and its holding: the paper's comparison is
      # that one. Return per goal is no fairer: it charges the TD3 actor's single goal with its
      # ~96 steps of holding and each MPC goal with ~6 steps, so it favours MPC by construction.
      - metric: {name: episode_return, window: [100, 199], actor: td3}
        worse_metric: {name: episode_return, window: [100, 199], actor: mpc}
        better: {label: mbmf, params.task: reach-next}
        worse: {label: mbmf, params.task: reach-next}
  - id: C7
    section: "4.3.1, Fig. 4b"
    text: With reach-stop and reach-break, the TD3 actor's reward is unstable (larger episode-to-episode variation than with reach-next).
    figure: fig4
    setup_differences:
      - "the paper gives no MPC horizon, sample count, T_phi size or refit length: the project's defaults (README, Fidelity)"
      - "every task setting gets the same 40,000 real steps, where the paper counts episodes"
    checks:
      # Variation of a quantity that does not scale with the goal's distance (the TD3 actor's
      # final-step success: std of its episode-to-episode changes), over the TD3 episodes that
      # end in the second half of the real-step budget (20,000-40,000): equal real steps in
      # every setting, though reach-break's short MPC episodes give its TD3 actor more episodes.
      - {metric: {name: success_variability, actor: td3, window: [20000, 40000], window_unit: steps}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-stop}}
      - {metric: {name: success_variability, actor: td3, window: [20000, 40000], window_unit: steps}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-break}}
