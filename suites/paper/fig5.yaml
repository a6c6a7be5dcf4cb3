# Fig. 5 (section 4.3.2): which actors' real transitions TD3 learns from.
# The experience setting decides only TD3's replay: T_phi learns from every real
# transition, of both actors, in every setting (the paper has one dataset D for both).
# 400 episodes: each actor gets 200 of its own.
name: fig5
description: >
  MB-MF (Alg. 2 as written) experience settings - TD3 updated with MPC only, TD3 only, or
  both actors' real experience; dense reward, 100-step episodes. T_phi learns from every
  real transition, the excluded actor's too (one dataset D, as in the paper).
algorithms:
  - name: mbmf-mpc
    label: mbmf
    params: {task: reach-next, virtual_updates: 2}
    axes:
      experience: [mpc, td3, both]
env:
  reward: dense
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 400}
evaluation: {every: 2000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {episodes: 8}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {episodes: 400}, evaluation: {every: 2000, episodes: 20}}
  # The pre-registered confirmation: C8 asks for 11 seeds, C9 for 9. 12,000 real steps: the
  # primary window ends at 10,000, where the paper's 400 episodes (40,000 steps) go on with every
  # arm at 1.0; evaluation every 250 steps on 50 goals over it. The dense rows are shared with
  # fig6's confirm profile (same configs, its seeds 5-13).
  confirm: {seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15], budget: {steps: 12000}, evaluation: {every: 250, episodes: 50}}

figures:
  - id: fig5
    title: "Fig. 5: experience settings - the TD3 actor's training episode return"
    caption: >
      (a) TD3 updated without TD3 experience (MPC only) and (b) without MPC experience (TD3
      only), each beside TD3 updated with both; TD3-actor episodes, moving average of 5,
      mean over seeds with a 95% bootstrap interval.
    x: episodes
    y: return
    smooth: 5
    panels:
      - title: "(a) without TD3 experience"
        curves:
          - {label: MPC experience only, actor: td3, select: {label: mbmf, params.experience: mpc}}
          - {label: MPC + TD3 experience, actor: td3, select: {label: mbmf, params.experience: both}}
      - title: "(b) without MPC experience"
        curves:
          - {label: TD3 experience only, actor: td3, select: {label: mbmf, params.experience: td3}}
          - {label: MPC + TD3 experience, actor: td3, select: {label: mbmf, params.experience: both}}
  - id: fig5-success
    title: "Fig. 5 (success): the TD3 policy's evaluation success per experience setting"
    x: episodes
    y: eval_success
    panels:
      - title: "experience settings"
        curves:
          - {label: MPC only, select: {label: mbmf, params.experience: mpc}}
          - {label: TD3 only, select: {label: mbmf, params.experience: td3}}
          - {label: both, select: {label: mbmf, params.experience: both}}
claims:
  - id: C8
    section: "4.3.2, Fig. 5"
    text: TD3 updated with MPC and TD3 experience together beats TD3 updated with only one of them.
    figure: fig5-success
    rationale: >
      "Beats" over the learning phase, where the settings differ: the area under the evaluation
      success curve over real steps 0-10,000 (the pilot's arms sit at 1.0 from 4,000-8,000 of their
      40,000 steps, so the whole run's area is decided by its first points), both above MPC-only and
      above TD3-only, paired by seed. The whole run's area is secondary.
    setup_differences:
      - "T_phi learns from every real transition, both actors' (the paper has one dataset D); only TD3's replay follows the experience setting"
    checks:
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {params.experience: both}, worse: {params.experience: mpc}, primary: true}
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {params.experience: both}, worse: {params.experience: td3}, primary: true}
      - {metric: eval_success_auc, better: {params.experience: both}, worse: {params.experience: mpc}}
      - {metric: eval_success_auc, better: {params.experience: both}, worse: {params.experience: td3}}
  - id: C9
    section: "4.3.2, Fig. 5"
    text: TD3 updated with only TD3 experience beats TD3 updated with only MPC experience.
    figure: fig5-success
    rationale: >
      As C8: the area under the evaluation success curve over real steps 0-10,000, TD3-only above
      MPC-only, paired by seed; the whole run's area is secondary.
    setup_differences:
      - "T_phi learns from every real transition, both actors' (the paper has one dataset D); only TD3's replay follows the experience setting"
    checks:
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {params.experience: td3}, worse: {params.experience: mpc}, primary: true}
      - {metric: eval_success_auc, better: {params.experience: td3}, worse: {params.experience: mpc}}
