# Paper section 4.3, Fig. 3: TD3 with UVFA (no HER), dense vs sparse reward. The runs are
# the same configs as fig2's td3 rows, so they share run ids and are computed once.
name: fig3
description: >
  Paper Fig. 3 (section 4.3): TD3 with a universal value function approximator (observation
  and goal concatenated), no HER, random goals, 100-step episodes: dense (a) vs sparse (b) reward.
# SB3 rows run as practitioners run them on FetchReach (rl-baselines3-zoo's FetchReach-v1
# entries, README): observation and goal normalisation, Gaussian exploration noise 0.2.
algorithms:
  - {name: td3, label: td3, params: {normalize: true, action_noise: 0.2}}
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
  # Shares its runs with fig2's confirm profile (same configs and seeds). C5 asks 9 (the floor;
  # the pilot: difference 0.29 [0.19, 0.40], 5 of 5 pairs); it runs fig2's 11, paired by seed.
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
    budget: {episodes: 200}
    evaluation: {every: 1000, episodes: 50}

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
    rationale: >
      "Learns better" over the whole of Fig. 3's training: the area under the evaluation success
      curve, dense above sparse, paired by seed.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
    checks:
      - {metric: eval_success_auc, better: {env.reward: dense}, worse: {env.reward: sparse}, primary: true}
