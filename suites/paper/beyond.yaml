# Beyond the paper: the choices that make Alg. 2 faster than the paper's literal version,
# each a named variant in this figure of its own. The paper suites (fig4-fig8) run the
# literal version: virtual transitions (s, a, r, T_phi(s, a)) with the replayed action and
# reward (Alg. 2 line 13), and T_phi refit once per while-iteration (line 3).
name: beyond
description: >
  Beyond the paper - Alg. 2 (mbmf-mpc, HER, P=2 virtual updates, reach-next) as the paper
  writes it against the best variant found so far: virtual transitions from the TD3
  actor's noisy action with the reward recomputed from T_phi's prediction (Dyna/MBPO-style)
  and T_phi refit before every episode; model-free TD3 + HER on the same TD3 agent as the
  reference. Sparse reward, random goals, 50-step episodes; seeds nobody tunes on.
algorithms:
  - name: mbmf-mpc
    label: alg2-paper
    params: {her: true, task: reach-next, experience: both, virtual_updates: 2}
  - name: mbmf-mpc
    label: alg2-actor-variant
    params: {her: true, task: reach-next, experience: both, virtual_updates: 2, virtual_action: actor, refit: episode}
  - name: mf-td3
    label: mf-td3-her
    params: {her: true}
  # The update-rate control: with T_phi's accuracy gate open, Alg. 2 and 3 make 6 TD3 updates per
  # real step (2 real, each with P=2 virtual); this model-free row makes as many, so the
  # model-based rows can also be read at equal updates.
  - name: mf-td3
    label: mf-td3-her-6-updates
    params: {her: true, updates_per_step: 6}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0, 1, 2, 3, 4]
budget: {steps: 2000}
evaluation: {every: 50, episodes: 20}
profiles:
  quick:
    seeds: [0]
    budget: {steps: 400}
    evaluation: {every: 200, episodes: 5}
  paper:
    seeds: [0, 1, 2, 3, 4]
    budget: {steps: 2000}
  # The pre-registered confirmation: V2 at 8 seeds (the floor at Holm's 0.05/11). V1 asks for
  # more than the cap (the pilot: 2 of 5 seeds lean holds, difference -40 [-159, 79] steps):
  # Alg. 2 as written is not run here, nor the model-free rows, which no claim reads.
  confirm:
    exclude: [{label: alg2-paper}, {label: mf-td3-her}, {label: mf-td3-her-6-updates}]
    seeds: [5, 6, 7, 8, 9, 10, 11, 12]
    budget: {steps: 2000}

figures:
  - id: beyond
    title: "Beyond the paper: Alg. 2 as written vs its best variant - evaluation success of the TD3 policy"
    caption: >
      Beyond the paper. "Alg. 2 as written": virtual transitions (s, a, r, T_phi(s, a)),
      T_phi refit once per iteration. "Variant": the TD3 actor's noisy action in virtual
      transitions, reward from the prediction, T_phi refit before every episode. Both with
      HER and P=2; model-free TD3 + HER on the same TD3 agent for reference. Mean over
      seeds with a 95% bootstrap interval.
    x: steps
    y: eval_success
    panels:
      - title: "TD3 policy, sparse reward, 50-step episodes"
        curves:
          - {label: "Alg. 2 as written (paper)", select: {label: alg2-paper}}
          - {label: "Alg. 2, actor virtual actions + refit every episode (beyond the paper)", select: {label: alg2-actor-variant}}
          - {label: "model-free TD3 + HER (same agent)", select: {label: mf-td3-her}}
          - {label: "model-free TD3 + HER, 6 updates per step (control)", select: {label: mf-td3-her-6-updates}}
claims:
  - id: V1
    section: "beyond the paper"
    text: The variant (actor virtual actions, refit before every episode) reaches 90% evaluation success in fewer real steps than Alg. 2 as written.
    figure: beyond
    rationale: Real steps to 90% evaluation success, restricted at the budget plus one evaluation period, paired by seed.
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: alg2-actor-variant}, worse: {label: alg2-paper}, primary: true}
  - id: V2
    section: "beyond the paper"
    text: The variant reaches 90% evaluation success within 1,000 real steps.
    figure: beyond
    rationale: The mean real steps to 90%, restricted at the budget plus one evaluation period (a censored seed counts there, above 1,000).
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, select: {label: alg2-actor-variant}, at_most: 1000, primary: true}
