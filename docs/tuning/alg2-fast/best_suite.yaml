name: alg2-fast-best
description: Best params of study alg2-fast (objective steps_to_success(>= 0.9)) against
  the base params, on seeds [3, 4, 5], which tuning did not see.
algorithms:
- name: mbmf-mpc
  label: mbmf-mpc-tuned
  params:
    her: true
    task: reach-next
    experience: both
    virtual_updates: 2
    virtual_action: actor
    refit: episode
    warmup_steps: 100
    learning_starts: 64
    updates_per_step: 2
    net_arch:
    - 64
    - 64
    model_hidden:
    - 128
    - 128
    learning_rate: 0.001
    action_noise: 0.2
- name: mbmf-mpc
  label: mbmf-mpc-base
  params:
    her: true
    task: reach-next
    experience: both
    virtual_updates: 2
    virtual_action: actor
    refit: episode
env:
  reward: sparse
  goal: random
  horizon: 50
seeds:
- 3
- 4
- 5
budget:
  steps: 1000
evaluation:
  every: 50
  episodes: 20
figures:
- id: alg2-fast-best
  title: 'alg2-fast: tuned vs base params on fresh seeds'
  x: steps
  y: eval_success
  panels:
  - curves:
    - label: tuned
      select:
        label: mbmf-mpc-tuned
    - label: base
      select:
        label: mbmf-mpc-base
claims:
- id: tuned-beats-base
  section: study alg2-fast
  text: The tuned params beat the base params on steps_to_success(>= 0.9) on fresh
    seeds.
  figure: alg2-fast-best
  checks:
  - metric:
      name: steps_to_success
    better:
      label: mbmf-mpc-tuned
    worse:
      label: mbmf-mpc-base
