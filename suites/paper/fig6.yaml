# Fig. 6 (section 4.3.3): dense vs sparse reward, TD3 with vs without MPC experience.
# "Without MPC experience" has two readings, both run: Alg. 2 with experience=td3 (MPC still
# acts and trains T_phi, TD3 learns only from its own real transitions), and model-free TD3
# on the same TD3 agent (mf-td3: no model, no MPC at all). 400 episodes: each Alg. 2 actor
# gets 200 of its own; the model-free row gets the same 40,000 real steps.
name: fig6
description: >
  Reward setting - dense vs sparse, TD3 with (Alg. 2, experience=both) and without MPC
  experience (Alg. 2 with experience=td3, and model-free TD3 on the same agent), no HER,
  100-step episodes.
algorithms:
  - name: mbmf-mpc
    label: mbmf
    params: {task: reach-next, virtual_updates: 2}
    axes:
      experience: [both, td3]
  - name: mf-td3
    label: td3-model-free
    params: {her: false}
  # The update-rate control: with T_phi's accuracy gate open, Alg. 2 and 3 make 6 TD3 updates per
  # real step (2 real, each with P=2 virtual); this model-free row makes as many, so the
  # model-based rows can also be read at equal updates.
  - name: mf-td3
    label: td3-model-free-6-updates
    params: {her: false, updates_per_step: 6}
env:
  reward: [dense, sparse]
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 400}
evaluation: {every: 2000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {episodes: 8}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {episodes: 400}, evaluation: {every: 2000, episodes: 20}}
  # The pre-registered confirmation: C10, C11 at 9 seeds (the floor). 12,000 real steps (the
  # sparse arms learn by 8,000-12,000 in the pilot; the primary windows end at 10,000 dense and
  # 12,000 sparse); evaluation every 250 steps on 50 goals. C11b asks for far more than the cap
  # (its dense half: difference 0.034 [-0.227, 0.295] on 5 pairs), so, as C7, it is not run here:
  # neither the model-free rows nor their update-rate controls.
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13]
    budget: {steps: 12000}
    evaluation: {every: 250, episodes: 50}
    exclude: [{label: td3-model-free}, {label: td3-model-free-6-updates}]

figures:
  - id: fig6
    title: "Fig. 6: dense (a) vs sparse (b) reward - the TD3 actor's training episode return"
    caption: >
      TD3 with MPC experience (Alg. 2, experience both), without it (Alg. 2, experience td3:
      MPC still acts and trains the model), and model-free TD3 on the same TD3 agent
      (mf-td3); TD3-actor episodes (the x axis counts the TD3 actor's own episodes), moving
      average of 5, mean over seeds with a 95% bootstrap interval.
    x: episodes
    y: return
    smooth: 5
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: TD3 with MPC experience, actor: td3, select: {label: mbmf, params.experience: both, env.reward: dense}}
          - {label: TD3 without MPC experience, actor: td3, select: {label: mbmf, params.experience: td3, env.reward: dense}}
          - {label: model-free TD3 (same agent), actor: td3, select: {label: td3-model-free, env.reward: dense}}
          - {label: "model-free TD3, 6 updates per step (control)", actor: td3, select: {label: td3-model-free-6-updates, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: TD3 with MPC experience, actor: td3, select: {label: mbmf, params.experience: both, env.reward: sparse}}
          - {label: TD3 without MPC experience, actor: td3, select: {label: mbmf, params.experience: td3, env.reward: sparse}}
          - {label: model-free TD3 (same agent), actor: td3, select: {label: td3-model-free, env.reward: sparse}}
          - {label: "model-free TD3, 6 updates per step (control)", actor: td3, select: {label: td3-model-free-6-updates, env.reward: sparse}}
  - id: fig6-success
    title: "Fig. 6 (success): dense (a) vs sparse (b) reward - evaluation success of the TD3 policy"
    x: episodes
    y: eval_success
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: with MPC experience, select: {label: mbmf, params.experience: both, env.reward: dense}}
          - {label: without MPC experience, select: {label: mbmf, params.experience: td3, env.reward: dense}}
          - {label: model-free TD3, select: {label: td3-model-free, env.reward: dense}}
          - {label: "model-free TD3, 6 updates per step (control)", select: {label: td3-model-free-6-updates, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: with MPC experience, select: {label: mbmf, params.experience: both, env.reward: sparse}}
          - {label: without MPC experience, select: {label: mbmf, params.experience: td3, env.reward: sparse}}
          - {label: model-free TD3, select: {label: td3-model-free, env.reward: sparse}}
          - {label: "model-free TD3, 6 updates per step (control)", select: {label: td3-model-free-6-updates, env.reward: sparse}}
claims:
  - id: C10
    section: "4.3.3, Fig. 6"
    text: Dense reward trains better than sparse reward.
    figure: fig6-success
    rationale: >
      "Trains better" over the learning phase: the area under the evaluation success curve over
      real steps 0-12,000 (the pilot's sparse Alg. 2 arms reach 1.0 by 8,000-12,000, the dense ones
      by 4,000-8,000), dense above sparse, with experience=both and with experience=td3, paired by
      seed. The whole run's area is secondary.
    checks:
      - {metric: {name: eval_success_auc, window: [0, 12000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: both, env.reward: sparse}, primary: true}
      - {metric: {name: eval_success_auc, window: [0, 12000], window_unit: steps}, better: {label: mbmf, params.experience: td3, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}, primary: true}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: both, env.reward: sparse}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: td3, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}}
  - id: C11
    section: "4.3.3, Fig. 6"
    text: >
      TD3 with MPC experience beats TD3 without it, under dense and under sparse reward.
      Reading (a): "without" is Alg. 2 with experience=td3 (MPC still acts and trains T_phi).
    figure: fig6-success
    rationale: >
      "Beats" over each reward's learning phase: the area under the evaluation success curve over
      real steps 0-10,000 under dense reward and 0-12,000 under sparse reward (where the pilot's
      arms learn), experience=both above experience=td3, paired by seed; both must hold. The whole
      run's area is secondary.
    checks:
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: dense}, primary: true}
      - {metric: {name: eval_success_auc, window: [0, 12000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}, primary: true}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: mbmf, params.experience: td3, env.reward: dense}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: mbmf, params.experience: td3, env.reward: sparse}}
  - id: C11b
    section: "4.3.3, Fig. 6"
    family: project
    text: >
      C11, reading (b): TD3 with MPC experience (Alg. 2) beats plain model-free TD3 on the same
      TD3 agent, under dense and under sparse reward.
    figure: fig6-success
    rationale: >
      The project's second reading of C11, on C11's windows: the area under the evaluation success
      curve over real steps 0-10,000 (dense) and 0-12,000 (sparse), Alg. 2 above model-free TD3,
      paired by seed; both must hold.
    caveats:
      - "with T_phi's accuracy gate open, Alg. 2 makes 6 TD3 updates per real step (2 real, each with P=2 virtual) against mf-td3's 2: the primary endpoint compares them at different update rates; the secondary checks against the control rows (mf-td3 at 6 updates per step) read it at equal updates"
    checks:
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: td3-model-free, env.reward: dense}, primary: true}
      - {metric: {name: eval_success_auc, window: [0, 12000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: td3-model-free, env.reward: sparse}, primary: true}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: td3-model-free, env.reward: dense}}
      - {metric: eval_success_auc, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: td3-model-free, env.reward: sparse}}
      - {metric: {name: eval_success_auc, window: [0, 10000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: dense}, worse: {label: td3-model-free-6-updates, env.reward: dense}}
      - {metric: {name: eval_success_auc, window: [0, 12000], window_unit: steps}, better: {label: mbmf, params.experience: both, env.reward: sparse}, worse: {label: td3-model-free-6-updates, env.reward: sparse}}
