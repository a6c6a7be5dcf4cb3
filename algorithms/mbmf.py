"""The paper's model-based algorithms: MPC alone, Alg. 2 (MPC + TD3 with virtual updates)
and virtual training (section 4.3.4).

They compose separate pieces: a learned dynamics model and its trainer
(`harness.models`), a planner (`harness.planning`), a learned-model env
(`harness.envs.learned`), a replay buffer and hindsight relabelling (`algorithms.replay`)
and a TD3 learner (`algorithms.td3_learner`).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np
from pydantic import Field

from algorithms.replay import HindsightRelabeler, ReplayBuffer
from algorithms.td3_learner import TD3Learner, TD3UpdateRule
from harness.algorithm import Algorithm, AlgorithmConfig, Observation
from harness.envs.learned import LearnedModelEnv
from harness.envs.task import ReachTask
from harness.models import DynamicsModel, ModelTrainer, ModelTrainingConfig, TransitionData
from harness.models.training import FitResult
from harness.planning import Planner, RandomShooting, make_goal_cost

TaskSetting = Literal["reach-break", "reach-stop", "reach-next"]
Obs = dict[str, np.ndarray]

# FetchReach's achieved goal is the grip position, the observation's first three entries.
GOAL_SLICE = slice(0, 3)


class ModelBasedConfig(AlgorithmConfig):
    """T_phi, the random-shooting MPC actor and the MPC episodes' task setting."""

    model_hidden: list[int] = Field(default=[200, 200], min_length=1, description="T_phi's hidden layers")
    ensemble: int = Field(default=1, gt=0, description="T_phi members (predictions averaged)")
    model_learning_rate: float = Field(default=1e-3, gt=0)
    model_batch_size: int = Field(default=256, gt=0)
    model_steps: int = Field(default=500, gt=0, description="gradient steps per refit of T_phi (warm-started)")
    val_fraction: float = Field(default=0.1, gt=0, lt=1, description="real transitions held out to validate T_phi")
    gate_threshold: float = Field(default=0.1, gt=0, description="'T_phi accurate' when its validation MSE is below this fraction of predicting 'no change'")
    candidates: int = Field(default=1000, gt=0, description="random shooting: N action sequences")
    plan_horizon: int = Field(default=10, gt=0, description="random shooting: H steps")
    cost_shaping: float = Field(default=0.0, ge=0, description="sparse reward: weight of the distance added to the planning cost")
    warmup_steps: int = Field(default=200, gt=0, description="random-action real steps before T_phi is first fit")
    task: TaskSetting = Field(default="reach-stop", description="what an MPC episode does on reaching the goal (section 4.3.1)")


class _ModelBased(Algorithm):
    """Real data D, T_phi and the MPC actor, shared by all three algorithms."""

    Config: ClassVar[type[AlgorithmConfig]] = ModelBasedConfig
    default_actor = "mpc"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        c = self.config
        env = self.env.unwrapped
        self.task: ReachTask = env.task
        self.initial_grip = np.asarray(env.initial_gripper_xpos[:3], dtype=np.float64)
        self.horizon = self._horizon()
        self.obs_dim = self.env.observation_space["observation"].shape[0]
        self.goal_dim = self.env.observation_space["desired_goal"].shape[0]
        self.act_dim = self.env.action_space.shape[0]
        self.rng = np.random.default_rng(self.seed)
        self.data = TransitionData(self.obs_dim, self.act_dim, c.val_fraction, seed=self.seed)
        self.model = DynamicsModel(self.obs_dim, self.act_dim, c.model_hidden, c.ensemble)
        self.trainer = ModelTrainer(
            self.model,
            ModelTrainingConfig(learning_rate=c.model_learning_rate, batch_size=c.model_batch_size, steps=c.model_steps, gate_threshold=c.gate_threshold),
            seed=self.seed,
        )
        self.planner: Planner = RandomShooting(
            self.model, make_goal_cost(self.task, c.cost_shaping), self.act_dim,
            candidates=c.candidates, horizon=c.plan_horizon, goal_slice=GOAL_SLICE, seed=self.seed,
        )
        self.model_accurate = False
        self.fits = 0

    def _horizon(self) -> int:
        spec = getattr(self.env, "spec", None) or getattr(self.env.unwrapped, "spec", None)
        steps = getattr(spec, "max_episode_steps", None)
        # The harness builds every env with a TimeLimit; find it if `spec` does not say.
        env = self.env
        while steps is None and hasattr(env, "env"):
            steps = getattr(env, "_max_episode_steps", None)
            env = env.env
        if steps is None:
            raise ValueError("the real env has no step limit (TimeLimit)")
        return int(steps)

    # ---- real data and T_phi ------------------------------------------------------
    def observe(self, obs: Obs, action: np.ndarray, next_obs: Obs, actor: str) -> None:
        """Every real transition goes to D; subclasses also feed their replay."""
        self.data.add(obs["observation"], action, next_obs["observation"])

    def fit_model(self) -> FitResult:
        result = self.trainer.fit(self.data)
        self.fits += 1
        for step, train_loss, val_loss in result.curve:
            self.log.model(fit=self.fits, iteration=step, curve_train_loss=train_loss, curve_val_error=val_loss)
        self.log.model(fit=self.fits, **result.record())
        self.model_accurate = result.accurate
        return result

    def warmup(self) -> None:
        """Random actions until `warmup_steps` real steps are in D (Alg. 2 needs a first D)."""
        while len(self.data) < self.config.warmup_steps:
            self.env.actor = "random"
            obs, _ = self.env.reset()
            for _ in range(self.horizon):
                action = self.rng.uniform(-1.0, 1.0, size=self.act_dim).astype(np.float32)
                next_obs, _, terminated, truncated, _ = self.env.step(action)
                self.observe(obs, action, next_obs, "random")
                obs = next_obs
                if terminated or truncated:
                    break
                if len(self.data) >= self.config.warmup_steps:
                    self.env.reset()  # cut the warm-up episode: the recorder logs it
                    break

    # ---- actors -------------------------------------------------------------------
    def mpc_action(self, obs: Obs) -> np.ndarray:
        return self.planner.plan(obs["observation"][None], obs["desired_goal"][None])[0]

    def set_goal(self, goal: np.ndarray) -> None:
        """Give the real env a new goal in place; its next observation carries it."""
        self.env.unwrapped.goal = np.asarray(goal, dtype=np.float64).copy()

    def after_real_step(self) -> None:
        """Called after every real step (TD3 updates in Alg. 2)."""

    def mpc_episode(self) -> None:
        """Episode one of Alg. 2: the MPC actor, with the task setting's semantics.

        reach-break ends the episode on reaching the goal; reach-stop holds the end
        effector where it reached the goal (zero motion) until the step limit;
        reach-next gives a new goal each time the goal is reached, until the limit.
        """
        setting = self.config.task
        self.env.actor = "mpc"
        obs, _ = self.env.reset()
        self.planner.reset(1)
        reached = False
        for _ in range(self.horizon):
            if reached and setting == "reach-stop":
                action = np.zeros(self.act_dim, dtype=np.float32)
            else:
                action = self.mpc_action(obs)
            next_obs, _, terminated, truncated, info = self.env.step(action)
            self.observe(obs, action, next_obs, "mpc")
            self.after_real_step()
            obs = next_obs
            if terminated or truncated:
                return
            if info.get("is_success", 0.0) > 0 and not reached:
                if setting == "reach-break":
                    self.env.reset()  # cut here: the recorder logs the shortened episode
                    return
                if setting == "reach-stop":
                    reached = True
                else:
                    goal = self.task.sample_goal(self.rng, self.initial_grip)
                    self.set_goal(goal)
                    obs = {**obs, "desired_goal": goal.copy()}
                    self.planner.reset(1)


class MPC(_ModelBased):
    """Random-shooting MPC on a T_phi trained on its own real data (no TD3): the
    MPC-controller row of Fig. 7. `predict` is the planner."""

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            self.fit_model()
            self.mpc_episode()

    def predict(self, observation: Observation) -> np.ndarray:
        self.planner.reset(len(observation["observation"]))
        return self.planner.plan(observation["observation"], observation["desired_goal"])


class TD3PartsConfig(ModelBasedConfig, TD3UpdateRule):
    """The TD3 actor-critic, its replay and its updates."""

    batch_size: int = Field(default=256, gt=0)
    buffer_size: int = Field(default=1_000_000, gt=0)
    action_noise: float = Field(default=0.2, ge=0, description="std of the TD3 actor's Gaussian exploration noise")
    updates_per_step: int = Field(default=2, ge=0, description="TD3 updates on real (or, for virtual, model) transitions per step")
    learning_starts: int = Field(default=256, ge=0, description="transitions in TD3's replay before it updates")
    her: bool = Field(default=False, description="hindsight relabelling (future strategy) of replayed transitions")
    n_sampled_goal: int = Field(default=4, gt=0, description="HER: relabelled goals per transition")


class _WithTD3(_ModelBased):
    """Adds the TD3 learner and its replay; `predict` is the TD3 actor."""

    Config: ClassVar[type[AlgorithmConfig]] = TD3PartsConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        c = self.config
        low = -1.0 if self.task.reward == "sparse" else -2.0
        self.td3 = TD3Learner(self.obs_dim, self.goal_dim, self.act_dim, c.update_rule(), reward_range=(low, 0.0))
        self.replay = ReplayBuffer(self.obs_dim, self.act_dim, self.goal_dim, c.buffer_size)
        self.relabel = HindsightRelabeler(c.n_sampled_goal) if c.her else None
        self._losses: list[dict[str, float]] = []

    def predict(self, observation: Observation) -> np.ndarray:
        return self.td3.act(observation["observation"], observation["desired_goal"])

    def explore(self, obs: Obs) -> np.ndarray:
        action = self.td3.act(obs["observation"][None], obs["desired_goal"][None])[0]
        action = action + self.config.action_noise * self.rng.standard_normal(self.act_dim)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def store(self, buffer: ReplayBuffer, obs: Obs, action: np.ndarray, next_obs: Obs) -> None:
        buffer.add(obs["observation"], action, next_obs["observation"], obs["desired_goal"], obs["achieved_goal"], next_obs["achieved_goal"])

    def refresh_normalizer(self) -> None:
        if len(self.replay):
            sample = self.replay.gather(np.arange(len(self.replay)))
            self.td3.fit_normalizer(sample["obs"], sample["goal"])

    def sample(self) -> dict[str, np.ndarray]:
        return self.replay.sample(self.config.batch_size, self.rng, self.task.compute_reward, self.relabel)

    def td3_update(self, batch: dict[str, np.ndarray]) -> None:
        self._losses.append(self.td3.update(batch))

    def flush_losses(self) -> None:
        if self._losses:
            keys = {k for losses in self._losses for k in losses}
            self.log.losses(**{k: float(np.mean([l[k] for l in self._losses if k in l])) for k in keys}, updates=float(self.td3.updates))
            self._losses = []


class MBMFConfig(TD3PartsConfig):
    """Alg. 2: which actors' real transitions TD3 learns from, and its virtual updates."""

    task: TaskSetting = Field(default="reach-next", description="what an MPC episode does on reaching the goal (section 4.3.1; reach-next was the paper's best)")
    experience: Literal["mpc", "td3", "both"] = Field(default="both", description="actors whose real transitions feed TD3 (section 4.3.2)")
    virtual_updates: int = Field(default=0, ge=0, description="P: extra TD3 updates on model-predicted transitions per real update, while T_phi is accurate")
    virtual_action: Literal["real", "actor", "random"] = Field(
        default="actor",
        description="action of a virtual transition from a replayed state: the replayed one (Alg. 2 literally: s, a, r, s-hat), the TD3 actor's plus exploration noise, or uniform",
    )


class MBMFMPC(_WithTD3):
    """Alg. 2: alternate an MPC-actor episode and a TD3-actor episode, refit T_phi on all
    real data between episodes; TD3 learns from the chosen actors' real transitions and,
    while T_phi passes its gate, from P virtual transitions per real one."""

    Config = MBMFConfig
    default_actor = "td3"

    def observe(self, obs: Obs, action: np.ndarray, next_obs: Obs, actor: str) -> None:
        super().observe(obs, action, next_obs, actor)
        if actor in {"mpc", "td3"} and self.config.experience in {actor, "both"}:
            self.store(self.replay, obs, action, next_obs)

    def virtual_batch(self, batch: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """(s, a', r-hat, s-hat, g) from a replayed batch's states and goals, s-hat = T_phi(s, a')."""
        mode = self.config.virtual_action
        if mode == "real":
            action = batch["action"]
        elif mode == "actor":
            action = self.td3.act(batch["obs"], batch["goal"])
            action = np.clip(action + self.config.action_noise * self.rng.standard_normal(action.shape), -1.0, 1.0)
        else:
            action = self.rng.uniform(-1.0, 1.0, size=batch["action"].shape)
        action = action.astype(np.float32)
        next_obs = self.model.predict(batch["obs"], action)
        reward = self.task.compute_reward(next_obs[:, GOAL_SLICE], batch["goal"]).astype(np.float32)
        return {"obs": batch["obs"], "goal": batch["goal"], "action": action, "reward": reward, "next_obs": next_obs}

    def after_real_step(self) -> None:
        c = self.config
        if len(self.replay) < max(1, c.learning_starts):
            return
        for _ in range(c.updates_per_step):
            batch = self.sample()
            self.td3_update(batch)
            if self.model_accurate:
                for _ in range(c.virtual_updates):
                    self.td3_update(self.virtual_batch(batch))
                    self.env.count_virtual(len(batch["obs"]))

    def td3_episode(self) -> None:
        """Episode two of Alg. 2: the TD3 actor with exploration noise, for a full episode."""
        self.env.actor = "td3"
        obs, _ = self.env.reset()
        for _ in range(self.horizon):
            action = self.explore(obs)
            next_obs, _, terminated, truncated, _ = self.env.step(action)
            self.observe(obs, action, next_obs, "td3")
            self.after_real_step()
            obs = next_obs
            if terminated or truncated:
                return

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            for episode in (self.mpc_episode, self.td3_episode):
                self.fit_model()
                self.refresh_normalizer()
                self.replay.start_episode()
                try:
                    episode()
                finally:
                    self.flush_losses()


class VirtualConfig(TD3PartsConfig):
    """Section 4.3.4: TD3 learns only inside the learned model."""

    virtual_episodes: int = Field(default=4, ge=1, description="learned-model episodes of the TD3 actor per real MPC episode")


class Virtual(_WithTD3):
    """MPC acts in the real env and its data trains T_phi; TD3 acts only in the
    learned-model env (start states from real data, goals from the task) and never sees a
    real transition. The harness evaluates the TD3 actor in the real env."""

    Config = VirtualConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.learned_env = LearnedModelEnv(
            self.model.predict, self.task, self.env.observation_space, self.env.action_space,
            start_states=self.data.observations, initial_grip=self.initial_grip, horizon=self.horizon, goal_slice=GOAL_SLICE,
        )
        self.learned_env.np_random, _ = gym.utils.seeding.np_random(self.seed)

    def virtual_episode(self) -> None:
        c = self.config
        obs, _ = self.learned_env.reset()
        self.replay.start_episode()
        for _ in range(self.horizon):
            action = self.explore(obs)
            next_obs, _, terminated, truncated, _ = self.learned_env.step(action)
            self.store(self.replay, obs, action, next_obs)
            self.env.count_virtual(1)
            obs = next_obs
            if len(self.replay) >= max(1, c.learning_starts):
                for _ in range(c.updates_per_step):
                    self.td3_update(self.sample())
            if terminated or truncated:
                break

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            result = self.fit_model()
            if result.accurate:
                for _ in range(self.config.virtual_episodes):
                    self.virtual_episode()
                self.refresh_normalizer()
                self.flush_losses()
            self.mpc_episode()
