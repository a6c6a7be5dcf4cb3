# A tiny suite used by the tests: two algorithms x both rewards x two seeds.
name: smoke
description: Harness smoke test - a few hundred real steps per run.
algorithms:
  - name: td3
    label: td3-her
    params: {her: true, learning_starts: 100, net_arch: [64, 64], batch_size: 64}
  - name: oracle
env:
  reward: [sparse, dense]
  goal: random
  horizon: 50
seeds: [0, 1]
budget: {steps: 300}
evaluation: {every: 100, episodes: 5}
profiles:
  quick: {seeds: [0], budget: {steps: 200}}
  paper: {seeds: [0, 1, 2], budget: {steps: 1000}}
