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
figures:
  - id: smoke-return
    title: "Smoke: training episode return"
    x: episodes
    y: return
    smooth: 2
    panels:
      - title: sparse
        curves:
          - {label: td3+HER, select: {label: td3-her, env.reward: sparse}}
          - {label: oracle, select: {algorithm: oracle, env.reward: sparse}}
      - title: dense
        curves:
          - {label: td3+HER, select: {label: td3-her, env.reward: dense}}
          - {label: oracle, select: {algorithm: oracle, env.reward: dense}}
  - id: smoke-success
    title: "Smoke: evaluation success"
    x: steps
    y: eval_success
    panels:
      - curves:
          - {label: td3+HER, select: {label: td3-her}}
          - {label: oracle, select: {algorithm: oracle}}
claims:
  - id: SM1
    section: smoke
    text: The oracle beats a barely trained td3+HER.
    figure: smoke-success
    checks:
      - {metric: eval_success_auc, better: {algorithm: oracle}, worse: {label: td3-her}}
  - id: SM2
    section: smoke
    text: The oracle reaches at least 95% success.
    checks:
      - {metric: final_eval_success, select: {algorithm: oracle}, at_least: 0.95}
