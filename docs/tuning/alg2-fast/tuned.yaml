# The tuned variant beyond the paper: the alg2-fast study's best trial (suites/tune/alg2_fast.yaml,
# trial #1: 483 real steps to 90% on the study's seeds 0-2) on seeds 0-4. Alg. 2 with HER,
# virtual updates from the actor's action, T_phi refit before every episode, a 100-step random
# warm-up, TD3 learning from 64 transitions, 2x64 TD3 nets and a 2x128 T_phi.
name: alg2-tuned
description: the tuned variant beyond the paper (alg2-fast study, best trial), seeds 0-4, against Alg. 2 as written
algorithms:
  - {name: mbmf-mpc, label: alg2-tuned, params: {her: true, task: reach-next, experience: both, virtual_updates: 2, virtual_action: actor, refit: episode, warmup_steps: 100, learning_starts: 64, updates_per_step: 2, net_arch: [64, 64], model_hidden: [128, 128], learning_rate: 0.001, action_noise: 0.2}}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0, 1, 2, 3, 4]
budget: {steps: 1000}
evaluation: {every: 50, episodes: 20}
figures:
  - id: alg2-tuned
    title: "Beyond the paper: the tuned Alg. 2 variant - evaluation success of the TD3 policy"
    caption: Mean over seeds 0-4 with a 95% bootstrap interval; 20 evaluation goals every 50 real steps.
    x: steps
    y: eval_success
    panels:
      - title: tuned variant
        curves:
          - {label: alg2-tuned, select: {label: alg2-tuned}}
