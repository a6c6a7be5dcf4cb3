# The model-free baselines' acceptance runs: sparse reward, random goals, 50-step episodes
# (gymnasium's FetchReach default), 10,000 real steps. SB3's TD3 and DDPG are the external
# reference; mf-td3 is TD3 + HER on the project's own agent (the one Alg. 2 and 3 use),
# checked for parity against SB3's TD3 + HER (claim B3).
name: baselines
description: >
  Model-free baselines on FetchReach-v4 (sparse reward, random goals, 50-step episodes,
  10,000 real steps): TD3 and DDPG with HER (stable-baselines3), TD3 without HER, TD3 + HER
  on the project's own agent (mf-td3, the model-free row of the model-based comparisons),
  and the oracle and random reference rows.
algorithms:
  - {name: td3, label: td3-her, params: {her: true}}
  - {name: ddpg, label: ddpg-her, params: {her: true}}
  - {name: td3, label: td3}
  - {name: mf-td3, label: mf-td3-her, params: {her: true}}
  - {name: oracle, label: oracle}
  - {name: random, label: random}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0]
budget: {steps: 10000}
evaluation: {every: 500, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {steps: 2000}}
  paper: {seeds: [0, 1, 2, 3, 4]}
figures:
  - id: baselines-success
    title: "Baselines: evaluation success on sparse FetchReach (50-step episodes)"
    x: steps
    y: eval_success
    panels:
      - curves:
          - {label: TD3 + HER, select: {label: td3-her}}
          - {label: DDPG + HER, select: {label: ddpg-her}}
          - {label: TD3 (no HER), select: {label: td3}}
          - {label: "TD3 + HER, project's agent (mf-td3)", select: {label: mf-td3-her}}
          - {label: oracle, select: {label: oracle}}
          - {label: random, select: {label: random}}
claims:
  - id: B1
    section: "issue 2"
    text: TD3 + HER and DDPG + HER reach 90% evaluation success within 10,000 real steps.
    figure: baselines-success
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, select: {label: td3-her}, at_most: 10000}
      - {metric: {name: steps_to_success, threshold: 0.9}, select: {label: ddpg-her}, at_most: 10000}
  - id: B2
    section: "issue 2"
    text: The oracle reaches at least 95% success and random stays below 10%.
    figure: baselines-success
    checks:
      - {metric: final_eval_success, select: {label: oracle}, at_least: 0.95}
      - {metric: final_eval_success, select: {label: random}, at_most: 0.1}
  - id: B3
    section: "issue 13"
    text: >
      TD3 + HER on the project's own agent (mf-td3, used as the model-free row beside Alg. 2
      and 3) is not worse than stable-baselines3's TD3 + HER - real steps to 90% evaluation
      success within one evaluation period (500 steps) of SB3's, or fewer.
    figure: baselines-success
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mf-td3-her}, worse: {label: td3-her}, relation: not_worse, margin: 500}
