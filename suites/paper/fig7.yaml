# Fig. 7 (section 4.3.4): virtual training. TD3 trained only in the learned model
# (`virtual`), TD3 trained on real experience (Alg. 2, `mbmf-mpc`) and the MPC controller
# alone (`mpc`), under dense and sparse reward, without HER, 300 episodes.
# Like for like: the three rows share the task setting (reach-next) of their MPC episodes
# and differ only in where TD3's experience comes from. real-td3 is Alg. 2 with no
# virtual updates (real transitions only); virtual-td3's learned-model episodes start from
# the real env's reset state with goals from the task, like a real episode.
name: fig7
description: >
  Virtual TD3 (only learned-model experience, episodes from the real env's reset state)
  vs real TD3 (Alg. 2 with no virtual updates) vs the MPC controller, all with reach-next
  MPC episodes; dense and sparse reward, no HER.
algorithms:
  - name: virtual
    label: virtual-td3
    params: {task: reach-next, virtual_start: reset}
  - name: mbmf-mpc
    label: real-td3
    params: {task: reach-next, experience: both, virtual_updates: 0}
  - name: mpc
    label: mpc
    params: {task: reach-next}
env:
  reward: [dense, sparse]
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 300}
evaluation: {every: 3000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {episodes: 6}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {episodes: 300}, evaluation: {every: 3000, episodes: 20}}
  # The pre-registered confirmation: C13, C14 at 9 seeds (the floor); C12 asks for more than
  # the cap. The paper's 300 episodes (C14 is read at episode 300); 50 goals. Real TD3 and MPC
  # under sparse reward serve Fig. 7b's picture and no primary endpoint: not run here.
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13]
    budget: {episodes: 300}
    evaluation: {every: 3000, episodes: 50}
    exclude: [{label: real-td3, env.reward: sparse}, {label: mpc, env.reward: sparse}]

figures:
  - id: fig7
    title: "Fig. 7: virtual training - evaluation return, dense (a) and sparse (b) reward"
    caption: >
      Virtual TD3 never acts in the real env, so every curve is the deterministic policy's
      evaluation return on the run's fixed goals (TD3 policy for virtual and real TD3, the
      planner for MPC), against real (MPC) training episodes; mean over seeds with a 95%
      bootstrap interval.
    x: episodes
    y: eval_return
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: dense}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: dense}}
          - {label: MPC controller, select: {label: mpc, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: sparse}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: sparse}}
          - {label: MPC controller, select: {label: mpc, env.reward: sparse}}
  - id: fig7-success
    title: "Fig. 7 (reachability): evaluation success, dense (a) and sparse (b) reward"
    x: episodes
    y: eval_success
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: dense}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: dense}}
          - {label: MPC controller, select: {label: mpc, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: sparse}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: sparse}}
          - {label: MPC controller, select: {label: mpc, env.reward: sparse}}
  - id: fig7-reached
    title: "Fig. 7 (reachability, section 4.3.4): the goal reached at some step of the evaluation episode"
    caption: >
      The paper's sparse criterion: an episode reached the goal when its return beats -T, that
      is, the goal was reached at some step; final-step success is in fig7-success. Mean over
      seeds with a 95% bootstrap interval.
    x: episodes
    y: eval_reached
    panels:
      - title: "(a) dense reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: dense}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: dense}}
          - {label: MPC controller, select: {label: mpc, env.reward: dense}}
      - title: "(b) sparse reward"
        curves:
          - {label: virtual TD3, select: {label: virtual-td3, env.reward: sparse}}
          - {label: real TD3 (Alg. 2), select: {label: real-td3, env.reward: sparse}}
          - {label: MPC controller, select: {label: mpc, env.reward: sparse}}
claims:
  - id: C12
    section: "4.3.4, Fig. 7a"
    text: Under dense reward, TD3 trained only on virtual experience is at least as good as TD3 trained on real experience, and both beat the MPC controller.
    figure: fig7
    rationale: >
      Fig. 7a's final evaluation return, paired by seed: virtual TD3 within 10% of real TD3's
      distance from the best return (non-inferiority), and each above MPC; all three must hold.
    checks:
      - {metric: final_eval_return, better: {label: virtual-td3, env.reward: dense}, worse: {label: real-td3, env.reward: dense}, relation: not_worse, margin: 0.1, margin_scale: worse_mean, primary: true}
      - {metric: final_eval_return, better: {label: virtual-td3, env.reward: dense}, worse: {label: mpc, env.reward: dense}, primary: true}
      - {metric: final_eval_return, better: {label: real-td3, env.reward: dense}, worse: {label: mpc, env.reward: dense}, primary: true}
  - id: C13
    section: "4.3.4, Fig. 7a"
    text: Under dense reward, the reachability (success rate) of virtual TD3, real TD3 and MPC is 100%.
    figure: fig7-reached
    rationale: >
      The paper's own criterion of section 4.3.4, the goal reached at some step of the episode, at
      the end of training: at least 95% (100% up to one goal in 20) for each of the three rows.
    checks:
      - {metric: final_eval_reached, select: {label: virtual-td3, env.reward: dense}, at_least: 0.95, primary: true}
      - {metric: final_eval_reached, select: {label: real-td3, env.reward: dense}, at_least: 0.95, primary: true}
      - {metric: final_eval_reached, select: {label: mpc, env.reward: dense}, at_least: 0.95, primary: true}
  - id: C14
    section: "4.3.4, Fig. 7b"
    text: Under sparse reward without HER, virtual TD3 still reaches above 90% success after 300 episodes.
    figure: fig7-reached
    rationale: >
      The paper's criterion of section 4.3.4 (reachability, return > -T) at its own episode count, 300.
    checks:
      - {metric: {name: eval_reached_at_episode, episode: 300}, select: {label: virtual-td3, env.reward: sparse}, at_least: 0.9, primary: true}
  - id: C13s
    section: "4.3.4, Fig. 7a"
    family: project
    text: C13 on final-step success instead of reachability - under dense reward, virtual TD3, real TD3 and MPC end at the goal in at least 95% of evaluation episodes.
    figure: fig7-success
    rationale: The project's stricter reading of C13, on final-step success.
    checks:
      - {metric: final_eval_success, select: {label: virtual-td3, env.reward: dense}, at_least: 0.95, primary: true}
      - {metric: final_eval_success, select: {label: real-td3, env.reward: dense}, at_least: 0.95, primary: true}
      - {metric: final_eval_success, select: {label: mpc, env.reward: dense}, at_least: 0.95, primary: true}
  - id: C14s
    section: "4.3.4, Fig. 7b"
    family: project
    text: C14 on final-step success instead of reachability - under sparse reward without HER, virtual TD3 ends at the goal in above 90% of evaluation episodes after 300 episodes.
    figure: fig7-success
    rationale: The project's stricter reading of C14, on final-step success.
    checks:
      - {metric: {name: eval_success_at_episode, episode: 300}, select: {label: virtual-td3, env.reward: sparse}, at_least: 0.9, primary: true}
