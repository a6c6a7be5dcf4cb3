# Tune the built-in TD3 + HER on sparse FetchReach (50-step episodes): what makes it
# reach 90% in fewer real steps?
name: td3-her
description: TD3 + HER hyperparameters on sparse FetchReach, scored on three seeds.
base:
  algorithm: td3
  params: {her: true}
  env: {reward: sparse, goal: random, horizon: 50}
  budget: {steps: 6000}
  evaluation: {every: 500, episodes: 20}
search:
  learning_rate: {type: float, low: 0.0001, high: 0.003, log: true}
  batch_size: {type: categorical, choices: [64, 128, 256]}
  net_arch: {type: categorical, choices: [[64, 64], [256, 256], [256, 256, 256]]}
  learning_starts: {type: int, low: 100, high: 1000, log: true}
  n_sampled_goal: {type: int, low: 2, high: 8}
  action_noise: {type: float, low: 0.05, high: 0.5}
objective: eval_success_auc        # area under the evaluation success curve
seeds: [0, 1, 2]
sampler: {type: tpe, seed: 0, n_startup_trials: 5}
# No pruning before step 1000 (marks 0, 500, 1000): up to then a trial may still be in its
# random warm-up (learning_starts reaches 1000), and pruning it would only punish the wait.
pruner: {type: median, n_startup_trials: 3, warmup_marks: 3}
enqueue:
  - {learning_rate: 0.001, batch_size: 256, net_arch: [256, 256, 256], learning_starts: 1000, n_sampled_goal: 4, action_noise: 0.1}
