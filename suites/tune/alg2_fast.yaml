# Tune the fastest variant beyond the paper (the `beyond` suite's alg2-actor-variant: Alg. 2
# with HER, virtual updates from the actor's action, T_phi refit before every episode) for
# real steps to 90% evaluation success on sparse FetchReach. Untuned it needs 600 real steps
# on each of seeds 0-4; the goal is 500 or fewer. Evaluations every 50 steps resolve that.
name: alg2-fast
description: Alg. 2 actor variant with HER - warm-up, update rates, P, TD3 and T_phi nets, step size - for real steps to 90%, three seeds.
base:
  algorithm: mbmf-mpc
  params: {her: true, task: reach-next, experience: both, virtual_updates: 2, virtual_action: actor, refit: episode}
  env: {reward: sparse, goal: random, horizon: 50}
  budget: {steps: 1000}
  evaluation: {every: 50, episodes: 20}
search:
  warmup_steps: {type: int, low: 50, high: 200, log: true}
  learning_starts: {type: int, low: 32, high: 256, log: true}
  updates_per_step: {type: int, low: 1, high: 4}
  virtual_updates: {type: int, low: 0, high: 4}
  net_arch: {type: categorical, choices: [[64, 64], [256, 256]]}
  model_hidden: {type: categorical, choices: [[128, 128], [200, 200]]}
  learning_rate: {type: float, low: 0.0003, high: 0.003, log: true}
  action_noise: {type: float, low: 0.05, high: 0.4}
objective: {name: steps_to_success, threshold: 0.9}    # minimised
seeds: [0, 1, 2]
sampler: {type: tpe, seed: 0, n_startup_trials: 6}
# No pruning in the first 300 real steps (marks 0-300): a trial may still be warming up.
pruner: {type: median, n_startup_trials: 4, warmup_marks: 7}
enqueue:
  - {warmup_steps: 200, learning_starts: 256, updates_per_step: 2, virtual_updates: 2, net_arch: [256, 256], model_hidden: [200, 200], learning_rate: 0.001, action_noise: 0.2}
  - {warmup_steps: 100, learning_starts: 64, updates_per_step: 2, virtual_updates: 2, net_arch: [64, 64], model_hidden: [128, 128], learning_rate: 0.001, action_noise: 0.2}
