# Paper section 4.2, Fig. 2: model-free DDPG and TD3 (UVFA) on FetchReach, 100-step episodes,
# with a fixed goal + dense reward, random goals + dense reward, random goals + sparse
# reward without and with HER.
name: fig2
description: >
  Paper Fig. 2 (section 4.2): DDPG (a) and TD3 (b) on FetchReach with 100-step episodes:
  fixed goal + dense reward, random goal + dense reward, random goal + sparse reward
  without HER and with HER (future strategy).
algorithms:
  - {name: ddpg, label: ddpg}
  - {name: ddpg, label: ddpg-her, params: {her: true}}
  - {name: td3, label: td3}
  - {name: td3, label: td3-her, params: {her: true}}
env:
  goal: [fixed, random]
  reward: [dense, sparse]
  horizon: 100
exclude:
  - {env.goal: fixed, env.reward: sparse}   # not in the paper
  - {label: ddpg-her, env.reward: dense}    # HER only with sparse reward, as in the paper
  - {label: td3-her, env.reward: dense}
  - {label: ddpg-her, env.goal: fixed}
  - {label: td3-her, env.goal: fixed}
seeds: [0, 1, 2, 3, 4]
budget: {episodes: 300}
evaluation: {every: 1000, episodes: 20}
profiles:
  quick:   # a first look at the pipeline: too short for the learners to converge
    seeds: [0, 1]
    budget: {episodes: 20}
    evaluation: {every: 500, episodes: 10}
    params: {learning_starts: 200}
  paper:
    seeds: [0, 1, 2, 3, 4]
    budget: {episodes: 300}
    evaluation: {every: 1000, episodes: 20}

figures:
  - id: fig2
    title: "Fig. 2: DDPG (a) and TD3 (b) on FetchReach - training episode return"
    caption: >
      Mean training-episode return over seeds (moving average of 10 episodes) with a 95%
      bootstrap interval over seeds. Sparse returns range from -100 (never at the goal) to 0;
      dense returns are the negative summed distance to the goal.
    x: episodes
    y: return
    smooth: 10
    panels:
      - title: "(a) DDPG"
        curves: &ddpg_curves
          - {label: "fixed goal, dense", select: {label: ddpg, env.goal: fixed, env.reward: dense}}
          - {label: "random goal, dense", select: {label: ddpg, env.goal: random, env.reward: dense}}
          - {label: "random goal, sparse", select: {label: ddpg, env.goal: random, env.reward: sparse}}
          - {label: "random goal, sparse + HER", select: {label: ddpg-her}}
      - title: "(b) TD3"
        curves: &td3_curves
          - {label: "fixed goal, dense", select: {label: td3, env.goal: fixed, env.reward: dense}}
          - {label: "random goal, dense", select: {label: td3, env.goal: random, env.reward: dense}}
          - {label: "random goal, sparse", select: {label: td3, env.goal: random, env.reward: sparse}}
          - {label: "random goal, sparse + HER", select: {label: td3-her}}
  - id: fig2-success
    title: "Fig. 2 (success): DDPG (a) and TD3 (b) - deterministic evaluation success"
    caption: >
      Success rate of the deterministic policy on the run's fixed, seeded evaluation goals,
      against training episodes; mean over seeds with a 95% bootstrap interval.
    x: episodes
    y: eval_success
    panels:
      - {title: "(a) DDPG", curves: *ddpg_curves}
      - {title: "(b) TD3", curves: *td3_curves}

claims:
  - id: C1
    section: "4.2, Fig. 2"
    text: With a fixed goal (dense reward) and with random goals and dense reward, both DDPG and TD3 converge within 200 episodes.
    figure: fig2-success
    setup_differences:
      - "the paper reads convergence off its training-reward curves and gives no DDPG/TD3 hyperparameters; here it is at least 90% evaluation success at episode 200, with stable-baselines3's defaults"
    checks:
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: ddpg, env.goal: fixed}, at_least: 0.9}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: ddpg, env.goal: random, env.reward: dense}, at_least: 0.9}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: td3, env.goal: fixed}, at_least: 0.9}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: td3, env.goal: random, env.reward: dense}, at_least: 0.9}
  - id: C2
    section: "4.2, Fig. 2"
    text: With random goals and sparse reward, without HER, both stay at the floor (episode reward around -100 for 100-step episodes).
    figure: fig2
    checks:
      - {metric: {name: final_return, last: 10}, select: {label: ddpg, env.reward: sparse}, at_most: -90}
      - {metric: {name: final_return, last: 10}, select: {label: td3, env.reward: sparse}, at_most: -90}
  - id: C3
    section: "4.2, Fig. 2"
    text: HER improves both DDPG and TD3 a great deal under sparse reward.
    figure: fig2-success
    checks:
      - {metric: eval_success_auc, better: {label: ddpg-her}, worse: {label: ddpg, env.reward: sparse}, margin: 0.2}
      - {metric: eval_success_auc, better: {label: td3-her}, worse: {label: td3, env.reward: sparse}, margin: 0.2}
  - id: C4
    section: "4.2, Fig. 2"
    text: With HER, TD3 converges much faster than DDPG.
    figure: fig2-success
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: both run stable-baselines3's defaults here, and their relative speed depends on them"
    checks:
      # "Much faster": TD3 + HER reaches 90% evaluation success in at most 2/3 of DDPG + HER's
      # real steps (ratio of the seed means, with a bootstrap interval). A seed that never gets
      # there counts at its budget plus one evaluation period (censored; the reason counts them):
      # a censored DDPG seed cannot make the check fail, nor a censored TD3 seed make it hold.
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: td3-her}, worse: {label: ddpg-her}, relation: ratio, max_ratio: 0.6667}
