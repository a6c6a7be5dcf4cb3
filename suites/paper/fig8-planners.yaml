# The planner benchmark (claims C15 and C16a, section 3.3): each planner alone on a
# frozen learned model. Per seed, every run collects the same 2000 real random-action steps,
# fits the same T_phi once on them (and, for the TD3 prior, trains a TD3 + HER actor offline
# on the same data), freezes everything and is evaluated with the planner as the policy.
# The end-of-run evaluation is the benchmark's number (the start one is the arm standing still).
# Sparse-cost ties are broken by the summed predicted distance in both planners (tie_break).
name: fig8-planners
description: >
  MPPI (zero prior), random shooting and MPPI seeded by an offline TD3 + HER actor, on a
  frozen T_phi fit on the same random real data per seed; sparse reward, random goals,
  50-step episodes; success against the number of sampled sequences (MPPI's K, random
  shooting's N) from 1 to 1024 (success saturates from 64 on; 4096 with 100 goals
  costs more than all the rest).
# Every entry spells out the same data and T_phi settings (data_steps, model_hidden,
# model_steps), so the runs of a seed share one T_phi.
algorithms:
  - name: planner-bench
    label: mppi-zero-prior
    params: {planner: mppi, prior: zero, data_steps: 2000, model_hidden: [128, 128], model_steps: 2000}
    axes: {samples: [1, 2, 4, 8, 16, 64, 256, 1024]}
  - name: planner-bench
    label: random-shooting
    params: {planner: random-shooting, data_steps: 2000, model_hidden: [128, 128], model_steps: 2000}
    axes: {samples: [1, 2, 4, 8, 16, 64, 256, 1024]}
  - name: planner-bench
    label: mppi-td3-prior
    params: {planner: mppi, prior: td3, data_steps: 2000, model_hidden: [128, 128], model_steps: 2000,
             td3_updates: 2000, net_arch: [64, 64], batch_size: 128}
    axes: {samples: [1, 2, 4, 8, 16, 64, 256, 1024]}
env: {reward: sparse, goal: random, horizon: 50}
seeds: [0, 1, 2]
# budget.steps must equal data_steps: the run's only real steps are the random data.
budget: {steps: 2000}
# 100 goals: a rate then moves in steps of 0.01, and the return separates the arms.
evaluation: {every: 0, episodes: 100}
profiles:
  # About a minute for all 15 runs: one seed, a tiny T_phi and TD3, a 5-step plan, 5 goals.
  # (Profiles cannot narrow a param axis, so every sample count runs, cheaply.)
  quick:
    seeds: [0]
    budget: {steps: 500}
    evaluation: {every: 0, episodes: 5}
    params: {data_steps: 500, model_hidden: [32, 32], model_steps: 300, plan_horizon: 5, td3_updates: 300, net_arch: [32, 32]}
  paper:   # 5 seeds like the other paper suites (the benchmark was first run on seeds 0-2)
    seeds: [0, 1, 2, 3, 4]
  # The pre-registered confirmation: 7 seeds for C15 and C16a (the floor at Holm's 0.05/3 is
  # 6, and the pilot asks 6: every seed leans holds, differences 7.15 [6.85, 7.45] and 3.59
  # [3.45, 3.74]); 100 goals as the pilot. Sample counts 1-64 only: the primary endpoints read
  # 1-16, the secondary ones 16 and 64; 256 and 1,024 cost two thirds of a seed's time and no
  # endpoint reads them (param_to_reach then censors at 64).
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11]
    exclude: [{params.samples: 256}, {params.samples: 1024}]

figures:
  - id: fig8-planners
    title: "Planners alone on a frozen T_phi: final-step success against the number of sampled sequences"
    caption: >
      Sparse reward, random goals, 50-step episodes. Each run: 2000 real random-action steps,
      T_phi (an MLP, 128x128) fit once on them, the planner (H=10) then evaluated on 100 goals
      per seed; mean over seeds with a 95% bootstrap interval. MPPI: K perturbed sequences,
      lambda 0.1, sigma 0.5, one update per step; random shooting: N uniform sequences; the TD3
      prior is a TD3 + HER actor trained offline on the same data. Both planners break
      sparse-cost ties by the summed predicted distance to the goal.
    x: params.samples
    xscale: log
    y: final_eval_success
    panels:
      - title: "final-step success"
        curves:
          - {label: "MPPI, zero prior", select: {label: mppi-zero-prior}}
          - {label: "random shooting", select: {label: random-shooting}}
          - {label: "MPPI, TD3 prior", select: {label: mppi-td3-prior}}
  - id: fig8-planners-reached
    title: "Planners alone on a frozen T_phi: goal reached at some step (section 4.3.4)"
    caption: As fig8-planners, with the reachability of section 4.3.4 (the goal reached at any step of the episode).
    x: params.samples
    xscale: log
    y: final_eval_reached
    panels:
      - title: "reached"
        curves:
          - {label: "MPPI, zero prior", select: {label: mppi-zero-prior}}
          - {label: "random shooting", select: {label: random-shooting}}
          - {label: "MPPI, TD3 prior", select: {label: mppi-td3-prior}}
  - id: fig8-planners-return
    title: "Planners alone on a frozen T_phi: evaluation return (minus the steps spent outside the goal ball)"
    caption: >
      As fig8-planners, with the sparse evaluation return: -1 for each of the 50 steps the grip
      is outside the 5 cm ball, so it counts how soon the goal is reached and whether it is
      held. Final-step success saturates at 64 samples and more; this does not.
    x: params.samples
    xscale: log
    y: final_eval_return
    panels:
      - title: "evaluation return"
        curves:
          - {label: "MPPI, zero prior", select: {label: mppi-zero-prior}}
          - {label: "random shooting", select: {label: random-shooting}}
          - {label: "MPPI, TD3 prior", select: {label: mppi-td3-prior}}
claims:
  - id: C15
    section: "3.3, Alg. 3 (never run in the paper); the planner benchmark"
    family: proposals
    text: >
      MPPI needs fewer samples than random shooting for the same success: on the same frozen
      T_phi, MPPI with a zero prior plans better than random shooting at equal, small numbers of
      sampled sequences.
    figure: fig8-planners-return
    rationale: >
      "Fewer samples for the same success" is, at equal samples, the better plan: the evaluation
      return (minus the steps spent outside the goal ball, 100 goals) averaged over K = N = 1, 2, 4,
      8 and 16, where the planners differ (final-step success saturates from 64 samples on), MPPI
      above random shooting, paired by seed (both plan on one T_phi per seed). The pilot's encoding,
      the smallest sample count reaching 90% final-step success, is secondary: it took only the
      values 16 or 64.
    checks:
      - metric: {name: param_mean, param: samples, of: final_eval_return}
        better: {label: mppi-zero-prior, params.samples: {any: [1, 2, 4, 8, 16]}}
        worse: {label: random-shooting, params.samples: {any: [1, 2, 4, 8, 16]}}
        primary: true
      - metric: {name: param_to_reach, param: samples, of: final_eval_success, level: 0.9}
        better: {label: mppi-zero-prior}
        worse: {label: random-shooting}
  - id: C16a
    section: "3.3, Alg. 3 (never run in the paper); the planner benchmark"
    family: proposals
    text: >
      MPPI seeded by the TD3 actor beats MPPI with a zero prior at equal K (on the same frozen
      T_phi).
    figure: fig8-planners-return
    rationale: >
      As C15: the evaluation return averaged over K = 1, 2, 4, 8 and 16, where a prior can matter,
      the TD3 prior above the zero prior, paired by seed. Final-step success at K = 16 and 64 (the
      pilot's encoding, 0.85-1.0 already) is secondary.
    checks:
      - metric: {name: param_mean, param: samples, of: final_eval_return}
        better: {label: mppi-td3-prior, params.samples: {any: [1, 2, 4, 8, 16]}}
        worse: {label: mppi-zero-prior, params.samples: {any: [1, 2, 4, 8, 16]}}
        primary: true
      - {metric: final_eval_success, better: {label: mppi-td3-prior, params.samples: 16}, worse: {label: mppi-zero-prior, params.samples: 16}}
      - {metric: final_eval_success, better: {label: mppi-td3-prior, params.samples: 64}, worse: {label: mppi-zero-prior, params.samples: 64}}
