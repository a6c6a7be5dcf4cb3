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
# SB3 rows run as practitioners run them on FetchReach (rl-baselines3-zoo's FetchReach-v1
# entries, README): observation and goal normalisation, Gaussian exploration noise 0.2.
algorithms:
  - {name: td3, label: td3-her, params: {her: true, normalize: true, action_noise: 0.2}}
  - {name: ddpg, label: ddpg-her, params: {her: true, normalize: true, action_noise: 0.2}}
  - {name: td3, label: td3, params: {normalize: true, action_noise: 0.2}}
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
  # The pre-registered confirmation: B1, B2 at 8 seeds (the floor at Holm's 0.05/11; the pilot
  # asks 8). B3 is undecidable as designed: against normalised SB3 (90% at 1,500 steps on every
  # seed) the project's TD3 + HER sits on the 500-step margin (difference 500 [-260, 1260]), so
  # its mf-td3 row is not run here; nor TD3 without HER, which serves the figure and no claim.
  confirm: {seeds: [5, 6, 7, 8, 9, 10, 11, 12], exclude: [{label: td3}, {label: mf-td3-her}]}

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
    section: "the model-free acceptance runs"
    text: TD3 + HER and DDPG + HER reach 90% evaluation success within 10,000 real steps.
    figure: baselines-success
    rationale: >
      Scored per seed, reached 90% within the budget or not: a seed that never did is no
      measurement of when it would have. The endpoint is that more seeds reach it than not (the
      exact sign test of the reached fraction against one half), for each of the two rows; the
      mean restricted steps to 90% at most 10,000 is secondary.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
    checks:
      - {metric: {name: reached_success, threshold: 0.9}, select: {label: td3-her}, at_least: 0.5, primary: true}
      - {metric: {name: reached_success, threshold: 0.9}, select: {label: ddpg-her}, at_least: 0.5, primary: true}
      - {metric: {name: steps_to_success, threshold: 0.9}, select: {label: td3-her}, at_most: 10000}
      - {metric: {name: steps_to_success, threshold: 0.9}, select: {label: ddpg-her}, at_most: 10000}
  - id: B2
    section: "the model-free acceptance runs"
    text: The oracle reaches at least 95% success and random stays below 10%.
    figure: baselines-success
    checks:
      - {metric: final_eval_success, select: {label: oracle}, at_least: 0.95, primary: true}
      - {metric: final_eval_success, select: {label: random}, at_most: 0.1, primary: true}
  - id: B3
    section: "the parity check of the project's TD3"
    text: >
      TD3 + HER on the project's own agent (mf-td3, used as the model-free row beside Alg. 2
      and 3) is not worse than stable-baselines3's TD3 + HER - real steps to 90% evaluation
      success within one evaluation period (500 steps) of SB3's, or fewer.
    figure: baselines-success
    rationale: Non-inferiority on real steps to 90% (restricted at the budget plus one evaluation period), paired by seed, with a margin of one evaluation period.
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mf-td3-her}, worse: {label: td3-her}, relation: not_worse, margin: 500, primary: true}
