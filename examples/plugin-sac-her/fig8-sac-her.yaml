# SAC + HER (this plugin) beside the reference replication's Fig. 8 (Alg. 3), without
# recomputing it: every run, figure, claim and profile of fig8 is taken as it is, and only
# the sac-her row is new. It runs under fig8's protocol (sparse reward, random goals,
# 50-step episodes, 3,000 real steps, evaluation every 250 steps on 20 goals, fig8's seeds).
name: fig8-sac-her
description: >
  Fig. 8 (Alg. 3: MPPI seeded by the TD3 actor, Alg. 2, model-free TD3 + HER) with SAC + HER
  from the reachbench-sac-her plugin added under the same protocol.
extends: ../../suites/paper/fig8.yaml
algorithms:
  - {name: sac-her, label: sac-her}
figures:
  - extend: fig8
    panel: "TD3 policy"
    curves:
      - {label: "SAC + HER (plugin)", select: {label: sac-her}}
claims:
  - id: P2
    section: plugin example
    text: SAC + HER learns at least as fast as Alg. 3 (MPPI seeded by the TD3 actor) over fig8's 3,000 real steps.
    figure: fig8
    rationale: >
      fig8's primary endpoint for "learns faster": the area under the evaluation success curve
      over the 3,000-step learning phase, SAC + HER not worse than Alg. 3 by more than 0.1, paired by seed.
    checks:
      - {metric: {name: eval_success_auc, window: [0, 3000], window_unit: steps}, better: {label: sac-her}, worse: {label: mppi}, relation: not_worse, margin: 0.1, primary: true}
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: sac-her}, worse: {label: mppi}}
