# SAC + HER (this plugin) against the built-in TD3 + HER under one protocol.
name: plugin-sac-her
description: SAC + HER (external plugin) vs the built-in TD3 + HER on sparse FetchReach, 50-step episodes.
algorithms:
  - {name: sac-her, label: sac-her}
  - {name: td3, label: td3-her, params: {her: true}}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0, 1, 2]
budget: {steps: 10000}
evaluation: {every: 500, episodes: 20}
profiles:
  tiny: {seeds: [0, 1], budget: {steps: 200}, evaluation: {every: 100, episodes: 3}}
  quick: {seeds: [0, 1], budget: {steps: 3000}}
figures:
  - id: plugin-sac-her
    title: "SAC + HER (plugin) vs TD3 + HER (built-in)"
    x: steps
    y: eval_success
    panels:
      - curves:
          - {label: SAC + HER (plugin), select: {label: sac-her}}
          - {label: TD3 + HER, select: {label: td3-her}}
claims:
  - id: P1
    section: plugin example
    text: SAC + HER learns at least as fast as TD3 + HER (area under the success curve, within 0.1).
    figure: plugin-sac-her
    checks:
      - {metric: eval_success_auc, better: {label: sac-her}, worse: {label: td3-her}, relation: not_worse, margin: 0.1}
