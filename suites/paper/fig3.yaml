# Paper section 4.3, Fig. 3: TD3 with UVFA (no HER), dense vs sparse reward. The runs are
# the same configs as fig2's td3 rows, so they share run ids and are computed once.
name: fig3
description: >
  Paper Fig. 3 (section 4.3): TD3 with a universal value function approximator (observation
  and goal concatenated), no HER, random goals, 100-step episodes: dense (a) vs sparse (b) reward.
algorithms:
  - {name: td3, label: td3}
env:
  goal: random
  reward: [dense, sparse]
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 300}
evaluation: {every: 1000, episodes: 20}
profiles:
  quick:   # a first look at the pipeline: too short for the learners to converge
    seeds: [0, 1]
    budget: {episodes: 20}
    evaluation: {every: 500, episodes: 10}
    params: {learning_starts: 200}
  paper:
    seeds: [0, 1, 2, 3, 4]
    budget: {episodes: 300}
    evaluation: {every: 1000, episodes: 20}

figures:
  - id: fig3
    title: "Fig. 3: TD3 (UVFA) with dense (a) and sparse (b) reward"
    caption: Mean training-episode return (moving average of 10 episodes) with a 95% bootstrap interval over seeds.
    x: episodes
    y: return
    smooth: 10
    panels:
      - {title: "(a) dense reward", curves: [{label: "TD3, dense", select: {env.reward: dense}}]}
      - {title: "(b) sparse reward", curves: [{label: "TD3, sparse", select: {env.reward: sparse}}]}
  - id: fig3-success
    title: "Fig. 3 (success): TD3 (UVFA), dense vs sparse reward - evaluation success"
    x: episodes
    y: eval_success
    panels:
      - title: "dense vs sparse"
        curves:
          - {label: "TD3, dense", select: {env.reward: dense}}
          - {label: "TD3, sparse", select: {env.reward: sparse}}

claims:
  - id: C5
    section: "4.3, Fig. 3"
    text: TD3 (UVFA, no HER) learns better with dense than with sparse reward.
    figure: fig3-success
    checks:
      - {metric: eval_success_auc, better: {env.reward: dense}, worse: {env.reward: sparse}}
