# Beyond the paper: the same algorithms on MuJoCo and on the PyBullet port.
name: sim
description: >
  The simulator as an axis: TD3 + HER and the oracle on FetchReach under MuJoCo
  (gymnasium-robotics FetchReach-v4) and under reachbench's PyBullet port, sparse reward,
  random goals, 50-step episodes.
# SB3 rows run as practitioners run them on FetchReach (rl-baselines3-zoo's FetchReach-v1
# entries, README): observation and goal normalisation, Gaussian exploration noise 0.2.
algorithms:
  - {name: td3, label: td3-her, params: {her: true, normalize: true, action_noise: 0.2}}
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
  # The pre-registered confirmation: S2 at 8 seeds (the floor at Holm's 0.05/11).
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12]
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
    rationale: Equivalence within 0.1 as two one-sided tests (each simulator not worse than the other by 0.1), on final success and on the area under the success curve, paired by seed; all four must hold.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
    checks:
      - {metric: final_eval_success, better: {label: td3-her, env.sim: pybullet}, worse: {label: td3-her, env.sim: mujoco}, relation: not_worse, margin: 0.1, primary: true}
      - {metric: final_eval_success, better: {label: td3-her, env.sim: mujoco}, worse: {label: td3-her, env.sim: pybullet}, relation: not_worse, margin: 0.1, primary: true}
      - {metric: eval_success_auc, better: {label: td3-her, env.sim: pybullet}, worse: {label: td3-her, env.sim: mujoco}, relation: not_worse, margin: 0.1, primary: true}
      - {metric: eval_success_auc, better: {label: td3-her, env.sim: mujoco}, worse: {label: td3-her, env.sim: pybullet}, relation: not_worse, margin: 0.1, primary: true}
  - id: S2
    section: "beyond the paper (PyBullet port)"
    text: The oracle succeeds on at least 95% of goals on both simulators.
    figure: sim
    checks:
      - {metric: final_eval_success, select: {label: oracle, env.sim: mujoco}, at_least: 0.95, primary: true}
      - {metric: final_eval_success, select: {label: oracle, env.sim: pybullet}, at_least: 0.95, primary: true}
