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
  # The update-rate control: with T_phi's accuracy gate open, Alg. 2 and 3 make 6 TD3 updates per
  # real step (2 real, each with P=2 virtual); this model-free row makes as many, so the
  # model-based rows can also be read at equal updates.
  - {name: mf-td3, label: td3-her-6-updates, params: {her: true, updates_per_step: 6}}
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
  # The pre-registered confirmation: C16b asks for 18 seeds (at Holm's 0.05/3 over the paper's
  # proposals); the paper's 3,000 steps, evaluation every 250 steps on 50 goals. The rows no
  # primary endpoint reads (MPPI's zero prior and K=64, the update-rate control) are not run.
  confirm:
    exclude: [{label: mppi-zero-prior}, {label: mppi-k64}, {label: td3-her-6-updates}]
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22]
    budget: {steps: 3000}
    evaluation: {every: 250, episodes: 50}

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
          - {label: "TD3 + HER, 6 updates per step (control)", select: {label: td3-her-6-updates}}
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
  - id: C16b
    section: "3.3, Alg. 3 (never run in the paper)"
    family: proposals
    text: "The MPPI actor helps the TD3 actor: Alg. 3's TD3 learns faster than TD3 fed by random-shooting MPC (Alg. 2)."
    figure: fig8
    rationale: >
      "Learns faster" over the whole 3,000-step learning phase: the area under the TD3 policy's
      evaluation success curve (evaluated every 250 steps), Alg. 3 above Alg. 2, paired by seed.
      Real steps to 90% (restricted at the horizon) are secondary.
    caveats:
      - "Alg. 2 and Alg. 3 make the same number of TD3 updates per real step here (2 real, each with P=2 virtual, while the gate is open)"
    checks:
      - {metric: {name: eval_success_auc, window: [0, 3000], window_unit: steps}, better: {label: mppi}, worse: {label: mbmf-mpc}, primary: true}
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mppi}, worse: {label: mbmf-mpc}}
  - id: A3
    section: "beyond the paper"
    text: Alg. 3's TD3 policy reaches 90% success in fewer real steps than model-free TD3 + HER on the same TD3 agent.
    figure: fig8
    rationale: >
      Real steps to 90% evaluation success, restricted at the budget plus one evaluation period
      (every censored seed sits there), paired by seed.
    caveats:
      - "with T_phi's accuracy gate open, Alg. 3 makes 6 TD3 updates per real step (2 real, each with P=2 virtual) against mf-td3's 2: the primary endpoint compares them at different update rates; the secondary check against the control row (mf-td3 at 6 updates per step) reads it at equal updates"
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mppi}, worse: {label: td3-her}, primary: true}
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: mppi}, worse: {label: td3-her-6-updates}}
