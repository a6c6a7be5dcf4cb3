# Fig. 6 (section 4.3.3): dense vs sparse reward, TD3 with vs without MPC experience.
# "Without MPC experience" has two readings, both run: Alg. 2 with experience=td3 (MPC still
# acts and trains T_phi, TD3 learns only from its own real transitions), and model-free TD3
# on the same TD3 agent (mf-td3: no model, no MPC at all). 400 episodes: each Alg. 2 actor
# gets 200 of its own; the model-free row gets the same 40,000 real steps.
name: fig6
description: >
  Reward setting - dense vs sparse, TD3 with (Alg. 2, experience=both) and without MPC
  experience (Alg. 2 with experience=td3, and model-free TD3 on the same agent), no HER,
  100-step episodes.
algorithms:
  - name: mbmf-mpc
    label: mbmf
    params: {task: reach-next, virtual_updates: 2}
    axes:
      experience: [both, td3]
  - name: mf-td3
    label: td3-model-free
    params: {her: false}
env:
  reward: [dense, sparse]
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 400}
evaluation: {every: 2000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {episodes: 8}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {episodes: 400}, evaluation: {every: 2000, episodes: 20}}

figures:
  - id: fig6
    title: "Fig. 6: dense (a) vs sparse (b) reward - the TD3 actor's training episode return"
    caption: >
      TD3 with MPC experience (Alg. 2, experience both), without it (Alg. 2, experience td3:
      MPC still acts and trains the model), and model-free TD3 on the same TD3 agent
      (mf-td3); TD3-actor episodes (the x axis counts the TD3 actor's own episodes), moving
      average of 5, mean over seeds with a 95% bootstrap interval.
    x: episodes
    y: return
    smooth: 5
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: TD3 with MPC experience, actor: td3, select: {label: mbmf, params.experience: both, env.reward: dense}}
          - {label: TD3 without MPC experience, actor: td3, select: {label: mbmf, params.experience: td3, env.reward: dense}}
          - {label: model-free TD3 (same agent), actor: td3, select: {label: td3-model-free, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: TD3 with MPC experience, actor: td3, select: {label: mbmf, params.experience: both, env.reward: sparse}}
          - {label: TD3 without MPC experience, actor: td3, select: {label: mbmf, params.experience: td3, env.reward: sparse}}
          - {label: model-free TD3 (same agent), actor: td3, select: {label: td3-model-free, env.reward: sparse}}
  - id: fig6-success
    title: "Fig. 6 (success): dense (a) vs sparse (b) reward - evaluation success of the TD3 policy"
    x: episodes
    y: eval_success
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: with MPC experience, select: {label: mbmf, params.experience: both, env.reward: dense}}
          - {label: without MPC experience, select: {label: mbmf, params.experience: td3, env.reward: dense}}
          - {label: model-free TD3, select: {label: td3-model-free, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: with MPC experience, select: {label: mbmf, params.experience: both, env.reward: sparse}}
          - {label: without MPC experience, select: {label: mbmf, params.experience: td3, env.reward: sparse}}
          - {label: model-free TD3, select: {label: td3-model-free, env.reward: sparse}}
claims:
  - id: C10
    section: "4.3.3, Fig. 6"
    text: Dense reward trains better than sparse reward.
    figure: fig6-success
    checks:
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: both, env.reward: sparse}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: td3, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}}
  - id: C11
    section: "4.3.3, Fig. 6"
    text: >
      TD3 with MPC experience beats TD3 without it, under dense and under sparse reward.
      Reading (a): "without" is Alg. 2 with experience=td3 (MPC still acts and trains T_phi).
    figure: fig6-success
    checks:
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: dense}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}}
  - id: C11b
    section: "4.3.3, Fig. 6"
    text: >
      C11, reading (b): TD3 with MPC experience (Alg. 2) beats plain model-free TD3 on the same
      TD3 agent, under dense and under sparse reward.
    figure: fig6-success
    checks:
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: td3-model-free, env.reward: dense}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: td3-model-free, env.reward: sparse}}
