# Beyond the paper: the same algorithms on MuJoCo and on the PyBullet port.
name: sim
description: >
  The simulator as an axis: TD3 + HER and the oracle on FetchReach under MuJoCo
  (gymnasium-robotics FetchReach-v4) and under reachbench's PyBullet port, sparse reward,
  random goals, 50-step episodes.
algorithms:
  - {name: td3, label: td3-her, params: {her: true}}
  - {name: oracle, label: oracle}
env:
  sim: [mujoco, pybullet]
  reward: sparse
  goal: random
  horizon: 50
seeds: [0, 1, 2]
budget: {steps: 10000}
evaluation: {every: 500, episodes: 20}
profiles:
  quick:
    seeds: [0, 1]
    budget: {steps: 1500}
    evaluation: {every: 500, episodes: 10}
    params: {learning_starts: 200}
  paper:
    seeds: [0, 1, 2]
    budget: {steps: 10000}
figures:
  - id: sim
    title: "MuJoCo vs PyBullet: evaluation success"
    caption: Mean evaluation success over seeds with a 95% bootstrap interval; same algorithms, same protocol, only the physics differs.
    x: steps
    y: eval_success
    panels:
      - title: "(a) MuJoCo"
        curves:
          - {label: TD3 + HER, select: {label: td3-her, env.sim: mujoco}}
          - {label: oracle, select: {label: oracle, env.sim: mujoco}}
      - title: "(b) PyBullet"
        curves:
          - {label: TD3 + HER, select: {label: td3-her, env.sim: pybullet}}
          - {label: oracle, select: {label: oracle, env.sim: pybullet}}
claims:
  - id: S1
    section: "beyond the paper (PyBullet port)"
    text: TD3 + HER reaches comparable success on both simulators (final success and area under the success curve within 0.1 either way).
    figure: sim
    checks:
      - {metric: final_eval_success, better: {label: td3-her, env.sim: pybullet}, worse: {label: td3-her, env.sim: mujoco}, relation: not_worse, margin: 0.1}
      - {metric: final_eval_success, better: {label: td3-her, env.sim: mujoco}, worse: {label: td3-her, env.sim: pybullet}, relation: not_worse, margin: 0.1}
      - {metric: eval_success_auc, better: {label: td3-her, env.sim: pybullet}, worse: {label: td3-her, env.sim: mujoco}, relation: not_worse, margin: 0.1}
      - {metric: eval_success_auc, better: {label: td3-her, env.sim: mujoco}, worse: {label: td3-her, env.sim: pybullet}, relation: not_worse, margin: 0.1}
  - id: S2
    section: "beyond the paper (PyBullet port)"
    text: The oracle succeeds on at least 95% of goals on both simulators.
    figure: sim
    checks:
      - {metric: final_eval_success, select: {label: oracle, env.sim: mujoco}, at_least: 0.95}
      - {metric: final_eval_success, select: {label: oracle, env.sim: pybullet}, at_least: 0.95}
