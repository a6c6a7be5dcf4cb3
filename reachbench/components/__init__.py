"""The reusable model-based parts: the dynamics model T_phi (`models`), the planners
(`planning`), the learned env, the TD3 learner and agent, replay with HER.

Built from `reachbench.core` and `reachbench.envs`; the algorithms compose them.
"""
