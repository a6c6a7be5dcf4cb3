# Tune Alg. 2 (mbmf-mpc) on sparse FetchReach: the planner's N and H, the virtual update
# ratio P and TD3's update rate, scored by how fast the TD3 policy reaches 90% success.
name: mbmf-mpc
description: Alg. 2 - random-shooting candidates N, horizon H, virtual updates P - on sparse FetchReach, three seeds.
base:
  algorithm: mbmf-mpc
  params: {her: true, task: reach-next, experience: both}
  env: {reward: sparse, goal: random, horizon: 50}
  budget: {steps: 2000}
  evaluation: {every: 250, episodes: 20}
search:
  candidates: {type: int, low: 100, high: 2000, log: true}
  plan_horizon: {type: int, low: 3, high: 15}
  virtual_updates: {type: int, low: 0, high: 4}
  updates_per_step: {type: int, low: 1, high: 4}
  model_steps: {type: categorical, choices: [250, 500, 1000]}
objective: {name: steps_to_success, threshold: 0.9}    # minimised
seeds: [0, 1, 2]
sampler: {type: tpe, seed: 0, n_startup_trials: 5}
# Marks 0 and 250 never prune: the first 200 real steps are random warm-up before T_phi is fit.
pruner: {type: median, n_startup_trials: 3, warmup_marks: 2}
enqueue:
  - {candidates: 1000, plan_horizon: 10, virtual_updates: 2, updates_per_step: 2, model_steps: 500}
