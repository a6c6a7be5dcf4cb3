# Paper section 4.2, Fig. 2: model-free DDPG and TD3 (UVFA) on FetchReach, 100-step episodes,
# with a fixed goal + dense reward, random goals + dense reward, random goals + sparse
# reward without and with HER.
name: fig2
description: >
  Paper Fig. 2 (section 4.2): DDPG (a) and TD3 (b) on FetchReach with 100-step episodes:
  fixed goal + dense reward, random goal + dense reward, random goal + sparse reward
  without HER and with HER (future strategy).
# SB3 rows run as practitioners run them on FetchReach (rl-baselines3-zoo's FetchReach-v1
# entries, README): observation and goal normalisation, Gaussian exploration noise 0.2.
algorithms:
  - {name: ddpg, label: ddpg, params: {normalize: true, action_noise: 0.2}}
  - {name: ddpg, label: ddpg-her, params: {her: true, normalize: true, action_noise: 0.2}}
  - {name: td3, label: td3, params: {normalize: true, action_noise: 0.2}}
  - {name: td3, label: td3-her, params: {her: true, normalize: true, action_noise: 0.2}}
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
  # The pre-registered confirmation (fresh seeds, never the pilot's 0-4), from the power
  # analysis of the pilot with the normalised SB3 rows. C2 leans fails on both rows (normalised,
  # DDPG and TD3 learn without HER: mean return -53.5 [-83.7, -23.4] and -55.6 [-69.2, -42.0]
  # over episodes 1-200, 4 and 5 of 5 seeds above -90); a fail of one of its 2 checks must
  # reach 0.05/14/2, and the power analysis asks 11 seeds. C1, C4 and fig3's C5 ask 9 (the
  # floor at 0.05/14; C4 leans fails: TD3 + HER and DDPG + HER reach 90% at the same 2,000
  # steps on every seed). C3 asks for more than the cap (DDPG's improvement 0.35 [0.02, 0.68]
  # against a margin of 0.2) and takes the seeds its rows run for C2 and C4. So the rows without
  # HER under sparse reward run 11 seeds, and TD3's dense row too (C5 pairs it with TD3's
  # sparse one); the HER rows 9 (C4 pairs them; C3, which compares them with the rows without
  # HER, is then unpaired, 9 against 11 seeds, within the time cap); the fixed-goal rows and
  # DDPG's dense row, which only C1 reads, 9. 200 episodes: every primary endpoint of fig2 and
  # fig3 ends there (C1 at episode 200, C2 over episodes 1-200, C3 to C5 over the run). 50 goals.
  confirm:
    seeds: [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
    budget: {episodes: 200}
    evaluation: {every: 1000, episodes: 50}
    exclude:
      - {seed: 14, env.goal: fixed}
      - {seed: 15, env.goal: fixed}
      - {seed: 14, label: ddpg, env.reward: dense}
      - {seed: 15, label: ddpg, env.reward: dense}
      - {seed: 14, label: ddpg-her}
      - {seed: 15, label: ddpg-her}
      - {seed: 14, label: td3-her}
      - {seed: 15, label: td3-her}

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
    rationale: >
      "Converge within 200 episodes" is read at the paper's own horizon, episode 200, as
      evaluation success of at least 90% for each of the four rows the sentence names: all four
      must hold (one endpoint, an intersection-union test).
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
      - "the paper reads convergence off its training-reward curves and gives no DDPG/TD3 hyperparameters; here it is at least 90% evaluation success at episode 200, with the SB3 settings below"
    checks:
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: ddpg, env.goal: fixed}, at_least: 0.9, primary: true}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: ddpg, env.goal: random, env.reward: dense}, at_least: 0.9, primary: true}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: td3, env.goal: fixed}, at_least: 0.9, primary: true}
      - {metric: {name: eval_success_at_episode, episode: 200}, select: {label: td3, env.goal: random, env.reward: dense}, at_least: 0.9, primary: true}
  - id: C2
    section: "4.2, Fig. 2"
    text: With random goals and sparse reward, without HER, both stay at the floor (episode reward around -100 for 100-step episodes).
    figure: fig2
    rationale: >
      Fig. 2 gives no episode count, and the paper's horizon for the neighbouring claim is 200
      episodes ("converge within 200 episodes"): the primary endpoint is the mean training-episode
      return over episodes 1-200, at most -90 (within 10% of the -100 floor) for DDPG and for TD3.
      Episodes 201-300 are secondary: the paper says nothing of them.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
      - "the window: the paper's Fig. 2 gives no episode count; the primary endpoint reads episodes 1-200, the paper's horizon for C1, and episodes 201-300 are a secondary check"
    checks:
      - {metric: {name: episode_return, window: [1, 200]}, select: {label: ddpg, env.reward: sparse}, at_most: -90, primary: true}
      - {metric: {name: episode_return, window: [1, 200]}, select: {label: td3, env.reward: sparse}, at_most: -90, primary: true}
      - {metric: {name: episode_return, window: [201, 300]}, select: {label: ddpg, env.reward: sparse}, at_most: -90}
      - {metric: {name: episode_return, window: [201, 300]}, select: {label: td3, env.reward: sparse}, at_most: -90}
  - id: C3
    section: "4.2, Fig. 2"
    text: HER improves both DDPG and TD3 a great deal under sparse reward.
    figure: fig2-success
    rationale: >
      "A great deal" over the whole of Fig. 2's training: the area under the evaluation success
      curve with HER exceeds the one without by more than 0.2 (a fifth of the range), for DDPG and
      for TD3, paired by seed.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
    checks:
      - {metric: eval_success_auc, better: {label: ddpg-her}, worse: {label: ddpg, env.reward: sparse}, margin: 0.2, primary: true}
      - {metric: eval_success_auc, better: {label: td3-her}, worse: {label: td3, env.reward: sparse}, margin: 0.2, primary: true}
  - id: C4
    section: "4.2, Fig. 2"
    text: With HER, TD3 converges much faster than DDPG.
    figure: fig2-success
    rationale: >
      "Converges much faster" is time to convergence: real steps to 90% evaluation success, TD3 +
      HER at most 2/3 of DDPG + HER's. Steps to a level are survival data censored at the budget
      plus one evaluation period; every censored seed sits at that horizon, so min(T, horizon) is
      known for every seed and the paired test of 2/3 x DDPG - TD3 compares restricted mean times,
      and can fail when TD3 is the slower.
    setup_differences:
      - "the paper gives no DDPG/TD3 hyperparameters: the SB3 rows normalise observation and goals (VecNormalize) with Gaussian exploration noise 0.2, as rl-baselines3-zoo's FetchReach-v1 entries, and keep SB3's defaults otherwise (3x256 networks, batch 256, learning rate 1e-3, gamma 0.95, tau 0.05, one update per step, 1,000 random steps first); the verdict is conditional on them"
    checks:
      - {metric: {name: steps_to_success, threshold: 0.9}, better: {label: td3-her}, worse: {label: ddpg-her}, relation: ratio, max_ratio: 0.6667, primary: true}
