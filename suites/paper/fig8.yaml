# The paper's Algorithm 3 (section 3.3; proposed, never run in the paper): MPPI seeded by the
# TD3 actor, with HER and virtual updates, against Alg. 2 (random-shooting MPC) and
# model-free TD3 + HER on the same TD3 agent (mf-td3), on sparse reward with random goals.
# Virtual transitions as Alg. 3 line 22 writes them: (s, a, r, T_phi(s, a)).
name: fig8
description: >
  Alg. 3 (mbmf-mppi: MPPI with the TD3 actor as prior, HER, virtual updates) vs MPPI with a
  zero prior, vs Alg. 2 (mbmf-mpc: random-shooting MPC, here with HER) and model-free TD3 +
  HER on the same TD3 agent (mf-td3); sparse reward, random goals, 50-step episodes.
algorithms:
  - {name: mbmf-mppi, label: mppi, params: {task: reach-next, virtual_updates: 2}}
  - {name: mbmf-mppi, label: mppi-zero-prior, params: {task: reach-next, virtual_updates: 2, prior: zero}}
  - {name: mbmf-mppi, label: mppi-k64, params: {task: reach-next, virtual_updates: 2, samples: 64}}
  - {name: mbmf-mpc, label: mbmf-mpc, params: {task: reach-next, virtual_updates: 2, her: true}}
  - {name: mf-td3, label: td3-her, params: {her: true}}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0, 1, 2]
budget: {steps: 3000}
evaluation: {every: 250, episodes: 20}
profiles:
  quick:
    seeds: [0]
    budget: {steps: 600}
    evaluation: {every: 300, episodes: 5}
  paper:
    seeds: [0, 1, 2, 3, 4]
    budget: {steps: 3000}
figures:
  - id: fig8
    title: "Alg. 3 (proposed by the paper, run here): evaluation success of the TD3 policy"
    caption: >
      Sparse reward, random goals, 50-step episodes; the deterministic TD3 policy evaluated
      on each run's fixed goals, mean over seeds with a 95% bootstrap interval. Alg. 3 =
      MPPI (K=512, H=10) seeded by the TD3 actor; Alg. 2 = random-shooting MPC (N=1000).
    x: steps
    y: eval_success
    panels:
      - title: "TD3 policy"
        curves:
          - {label: "Alg. 3: MPPI + TD3 prior", select: {label: mppi}}
          - {label: "MPPI, zero prior", select: {label: mppi-zero-prior}}
          - {label: "MPPI, K=64", select: {label: mppi-k64}}
          - {label: "Alg. 2: random shooting", select: {label: mbmf-mpc}}
          - {label: "TD3 + HER (model-free, same agent)", select: {label: td3-her}}
  - id: fig8-planner
    title: "Alg. 3: the planning actor's own training episodes (return)"
    x: episodes
    y: return
    smooth: 3
    panels:
      - title: "planning actor (MPPI or random shooting)"
        curves:
          - {label: "MPPI + TD3 prior (K=512)", actor: mpc, select: {label: mppi}}
          - {label: "MPPI, zero prior (K=512)", actor: mpc, select: {label: mppi-zero-prior}}
          - {label: "MPPI + TD3 prior (K=64)", actor: mpc, select: {label: mppi-k64}}
          - {label: "random shooting (N=1000)", actor: mpc, select: {label: mbmf-mpc}}
claims:
  # C15 and C16's first half (MPPI seeded by TD3 vs a zero prior) are checked on frozen
  # models in fig8-planners.yaml, where T_phi is the same for every planner; here T_phi and
  # the data differ between runs, so only the learning half of C16 is checked.
  - id: C16b
    section: "3.3, Alg. 3 (never run in the paper)"
    text: "The MPPI actor helps the TD3 actor: Alg. 3's TD3 reaches 90% evaluation success in fewer real steps than TD3 fed by random-shooting MPC (Alg. 2)."
    figure: fig8
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mppi}, worse: {label: mbmf-mpc}}
  - id: A3
    section: "issue 6"
    text: Alg. 3's TD3 policy reaches 90% success in fewer real steps than model-free TD3 + HER on the same TD3 agent.
    figure: fig8
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mppi}, worse: {label: td3-her}}
