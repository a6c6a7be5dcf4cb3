# Fig. 4 (section 4.3.1): Alg. 2's MPC episodes under the three task settings.
# Each run alternates an MPC-actor episode and a TD3-actor episode; the /episodes channel's
# `actor` field separates the MPC actor's reward curve from the TD3 actor's.
name: fig4
description: MB-MF (Alg. 2) task settings reach-break / reach-stop / reach-next, dense reward, 100-step episodes.
algorithms:
  - name: mbmf-mpc
    label: mbmf
    params: {experience: both, virtual_updates: 2}
    axes:
      task: [reach-break, reach-stop, reach-next]
env:
  reward: dense
  goal: random
  horizon: 100
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 200}
evaluation: {every: 2000, episodes: 20}
profiles:
  quick: {seeds: [0], budget: {episodes: 8}, evaluation: {every: 200, episodes: 5}}
  paper: {seeds: [0, 1, 2, 3, 4], budget: {episodes: 200}, evaluation: {every: 2000, episodes: 20}}

figures:
  - id: fig4
    title: "Fig. 4: task settings of the MPC episodes - training episode return per actor"
    caption: >
      Alg. 2 alternates an MPC-actor episode and a TD3-actor episode; each curve is one
      actor's own episodes (moving average of 5), mean over seeds with a 95% bootstrap
      interval. (a) reach-next; (b) reach-stop and reach-break.
    x: episodes
    y: return
    smooth: 5
    panels:
      - title: "(a) reach-next"
        curves:
          - {label: TD3 actor, actor: td3, select: {label: mbmf, params.task: reach-next}}
          - {label: MPC actor, actor: mpc, select: {label: mbmf, params.task: reach-next}}
      - title: "(b) reach-stop and reach-break"
        curves:
          - {label: "TD3 actor, reach-stop", actor: td3, select: {label: mbmf, params.task: reach-stop}}
          - {label: "TD3 actor, reach-break", actor: td3, select: {label: mbmf, params.task: reach-break}}
          - {label: "MPC actor, reach-stop", actor: mpc, select: {label: mbmf, params.task: reach-stop}}
  - id: fig4-success
    title: "Fig. 4 (success): the TD3 policy's evaluation success per task setting"
    x: episodes
    y: eval_success
    panels:
      - title: "task settings"
        curves:
          - {label: reach-next, select: {label: mbmf, params.task: reach-next}}
          - {label: reach-stop, select: {label: mbmf, params.task: reach-stop}}
          - {label: reach-break, select: {label: mbmf, params.task: reach-break}}
claims:
  - id: C6
    section: "4.3.1, Fig. 4a"
    text: With reach-next, the TD3 actor's reward is stable after 100 episodes and higher than the MPC actor's.
    figure: fig4
    checks:
      - metric: {name: final_return, last: 20, actor: td3}
        worse_metric: {name: final_return, last: 20, actor: mpc}
        better: {label: mbmf, params.task: reach-next}
        worse: {label: mbmf, params.task: reach-next}
  - id: C7
    section: "4.3.1, Fig. 4b"
    text: With reach-stop and reach-break, the TD3 actor's reward is unstable (larger episode-to-episode variation than with reach-next).
    figure: fig4
    checks:
      - {metric: {name: return_variability, actor: td3}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-stop}}
      - {metric: {name: return_variability, actor: td3}, better: {label: mbmf, params.task: reach-next}, worse: {label: mbmf, params.task: reach-break}}
