"""The paper's model-based algorithms: MPC alone, Alg. 2 (MPC + TD3 with virtual updates)
and virtual training (section 4.3.4).

They compose separate pieces: a learned dynamics model and its trainer
(`reachbench.components.models`), a planner (`reachbench.components.planning`), a learned-model env
(`reachbench.components.learned_env`), a replay buffer and hindsight relabelling (`reachbench.components.replay`)
and the project's TD3 agent (`reachbench.components.td3_agent`, the same one the model-free row
`mf-td3` uses).

Where the paper's pseudo-code is explicit, the defaults follow it literally: virtual
transitions are `(s_t||g, a_t, r_t, T_phi(s_t, a_t)||g)` with the replayed action and
reward (Alg. 2 line 13), and T_phi is refit once per while-iteration (line 3). The other
choices (`virtual_action: actor`, `refit: episode`, `virtual_start: any`) are named
variants beyond the paper.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np
from pydantic import Field

from reachbench.components.env_info import episode_limit
from reachbench.components.learned_env import LearnedModelEnv
from reachbench.components.models import DynamicsModel, ModelTrainer, TransitionData
from reachbench.components.models.config import GatedModelConfig
from reachbench.components.models.training import FitResult
from reachbench.components.planning import Planner, RandomShooting, make_goal_cost
from reachbench.components.planning.config import PlanningConfig
from reachbench.components.replay import ReplayBuffer
from reachbench.components.td3_agent import GoalTD3Agent, TD3AgentConfig, explore_episode
from reachbench.components.td3_learner import TD3Learner
from reachbench.core.algorithm import Algorithm, AlgorithmConfig, Observation
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.envs.task import ReachTask

TaskSetting = Literal["reach-break", "reach-stop", "reach-next"]
Obs = dict[str, np.ndarray]

# FetchReach's achieved goal is the grip position, the observation's first three entries.
GOAL_SLICE = slice(0, 3)


class ModelBasedConfig(DeviceConfig):
    """T_phi (`model`), the random-shooting MPC actor (`planning`) and the MPC episodes' task setting."""

    model: GatedModelConfig = GatedModelConfig()
    planning: PlanningConfig = PlanningConfig()
    warmup_steps: int = Field(default=200, gt=0, description="random-action real steps before T_phi is first fit")
    task: TaskSetting = Field(
        default="reach-next",
        description="what an MPC episode does on reaching the goal (section 4.3.1; reach-next was the paper's best)",
    )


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
        self.horizon = episode_limit(self.env)
        self.obs_dim = self.env.observation_space["observation"].shape[0]
        self.goal_dim = self.env.observation_space["desired_goal"].shape[0]
        self.act_dim = self.env.action_space.shape[0]
        self.rng = np.random.default_rng(self.seed)
        self.device = resolve(c.device)
        self.data = TransitionData(self.obs_dim, self.act_dim, c.model.val_fraction, seed=self.seed)
        self.model = DynamicsModel(self.obs_dim, self.act_dim, c.model.hidden, c.model.ensemble, device=self.device)
        self.trainer = ModelTrainer(
            self.model,
            c.model.training(),
            seed=self.seed,
        )
        self.planner: Planner = RandomShooting(
            self.model,
            make_goal_cost(self.task, c.planning.cost_shaping),
            self.act_dim,
            candidates=c.planning.candidates,
            horizon=c.planning.horizon,
            goal_slice=GOAL_SLICE,
            seed=self.seed,
            device=self.device,
            tie_break=c.planning.tie_break,
        )
        self.model_accurate = False
        self.fits = 0
        self._reset_states: list[np.ndarray] = []

    # ---- snapshots: taken at the start of an episode of `train` (its `safe_point`) ----
    def state_dict(self) -> dict[str, Any]:
        return {
            "rng": self.rng.bit_generator.state,
            "data": self.data.state_dict(),
            "model": self.model.full_state_dict(),
            "trainer": self.trainer.state_dict(),
            "planner": self.planner.state_dict(),
            "model_accurate": self.model_accurate,
            "fits": self.fits,
            "reset_states": list(self._reset_states),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
        self.data.load_state_dict(state["data"])
        self.model.load_full_state_dict(state["model"])
        self.trainer.load_state_dict(state["trainer"])
        self.planner.load_state_dict(state["planner"])
        self.model_accurate, self.fits = state["model_accurate"], state["fits"]
        self._reset_states = list(state["reset_states"])

    def reset_real(self) -> Obs:
        """Reset the real env; its initial observation joins the reset states."""
        obs, _ = self.env.reset()
        self._reset_states.append(np.asarray(obs["observation"], dtype=np.float32).copy())
        return obs

    def reset_states(self) -> np.ndarray:
        """Every initial observation the real env has given: samples of its reset distribution."""
        return np.stack(self._reset_states) if self._reset_states else np.zeros((0, self.obs_dim), dtype=np.float32)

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
            obs = self.reset_real()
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
        obs = self.reset_real()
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
        self.warmup()  # a run resumed past the warm-up finds D full enough
        while True:
            self.safe_point()
            self.fit_model()
            self.mpc_episode()

    def predict(self, observation: Observation) -> np.ndarray:
        self.planner.reset(len(observation["observation"]))
        return self.planner.plan(observation["observation"], observation["desired_goal"])


class TD3PartsConfig(ModelBasedConfig):
    """T_phi and the MPC actor, plus the TD3 agent (`td3`: update rule, replay, exploration)."""

    td3: TD3AgentConfig = TD3AgentConfig()


class _WithTD3(_ModelBased):
    """Adds the TD3 agent; `predict` is the TD3 actor."""

    Config: ClassVar[type[AlgorithmConfig]] = TD3PartsConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.agent = GoalTD3Agent(
            self.obs_dim, self.goal_dim, self.act_dim, self.task, self.config.td3, self.rng, device=self.device
        )

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "agent": self.agent.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.agent.load_state_dict(state["agent"])

    @property
    def td3(self) -> TD3Learner:
        return self.agent.td3

    @property
    def replay(self) -> ReplayBuffer:
        return self.agent.replay

    def predict(self, observation: Observation) -> np.ndarray:
        return self.agent.act(observation["observation"], observation["desired_goal"])

    def flush_losses(self) -> None:
        self.agent.flush_losses(self.log.losses)


class MBMFConfig(TD3PartsConfig):
    """Alg. 2: which actors' real transitions TD3 learns from, its virtual updates, and when T_phi is refit."""

    experience: Literal["mpc", "td3", "both"] = Field(
        default="both",
        description="actors whose real transitions feed TD3 (section 4.3.2); T_phi learns from every real transition either way",
    )
    virtual_updates: int = Field(
        default=0,
        ge=0,
        description="P: extra TD3 updates on model-predicted transitions per real update, while T_phi is accurate",
    )
    virtual_action: Literal["literal", "real", "actor", "random"] = Field(
        default="literal",
        description=(
            "a virtual transition from a replayed (s, a, r, g): literal = (s, a, r, T_phi(s, a)), Alg. 2 line 13 as written; "
            "real = the replayed action with the reward recomputed from T_phi(s, a); actor = the TD3 actor's action plus "
            "exploration noise, reward from the prediction (Dyna/MBPO-style, beyond the paper); random = a uniform action"
        ),
    )
    refit: Literal["iteration", "episode"] = Field(
        default="iteration",
        description="when T_phi is refit: once per while-iteration, before its MPC episode (Alg. 2 line 3), or before every episode, MPC and TD3 alike (beyond the paper)",
    )


class MBMFMPC(_WithTD3):
    """Alg. 2: each while-iteration refits T_phi (`refit: iteration`), then runs an
    MPC-actor episode and a TD3-actor episode; after every real step TD3 makes
    `updates_per_step` updates on the chosen actors' replayed real transitions, each
    followed, while T_phi passes its gate, by P updates on virtual transitions made from
    the same batch."""

    Config = MBMFConfig
    default_actor = "td3"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._td3_turn = False  # whose episode comes next in the while-iteration: MPC's, then TD3's

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "td3_turn": self._td3_turn}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self._td3_turn = state["td3_turn"]

    def observe(self, obs: Obs, action: np.ndarray, next_obs: Obs, actor: str) -> None:
        super().observe(obs, action, next_obs, actor)
        if actor in {"mpc", "td3"} and self.config.experience in {actor, "both"}:
            self.agent.store(obs, action, next_obs)

    def virtual_batch(self, batch: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The virtual counterpart of a replayed batch: its states and goals, an action by
        `virtual_action`, the next state T_phi(s, a) and a reward (see the config field)."""
        mode = self.config.virtual_action
        if mode in ("literal", "real"):
            action = batch["action"]
        elif mode == "actor":
            action = self.agent.act(batch["obs"], batch["goal"])
            action = np.clip(action + self.config.td3.action_noise * self.rng.standard_normal(action.shape), -1.0, 1.0)
        else:
            action = self.rng.uniform(-1.0, 1.0, size=batch["action"].shape)
        action = action.astype(np.float32)
        next_obs = self.model.predict(batch["obs"], action)
        if mode == "literal":
            reward = batch["reward"]
        else:
            reward = self.task.compute_reward(next_obs[:, GOAL_SLICE], batch["goal"]).astype(np.float32)
        return {"obs": batch["obs"], "goal": batch["goal"], "action": action, "reward": reward, "next_obs": next_obs}

    def after_real_step(self) -> None:
        c = self.config
        if not self.agent.ready:
            return
        # literal and real virtual batches are a function of the replayed batch and T_phi
        # alone (neither moves between the P updates), so one prediction serves all P.
        reuse = c.virtual_action in ("literal", "real")
        for _ in range(c.td3.updates_per_step):
            batch = self.agent.sample()
            self.agent.update(batch)
            if self.model_accurate:
                virtual = None
                for _ in range(c.virtual_updates):
                    if virtual is None or not reuse:
                        virtual = self.virtual_batch(batch)
                    self.agent.update(virtual)
                    self.env.count_virtual(len(batch["obs"]))

    def _learn_from_td3_step(self, obs: Obs, action: np.ndarray, next_obs: Obs) -> None:
        self.observe(obs, action, next_obs, "td3")
        self.after_real_step()

    def td3_episode(self) -> None:
        """Episode two of Alg. 2: the TD3 actor with exploration noise, for a full episode."""
        self.env.actor = "td3"
        explore_episode(self.env, self.agent, self.horizon, self._learn_from_td3_step)

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            self.safe_point()
            if not self._td3_turn or self.config.refit == "episode":
                self.fit_model()
            self.agent.refresh_normalizer()
            self.agent.start_episode()
            try:
                (self.td3_episode if self._td3_turn else self.mpc_episode)()
            finally:
                self.flush_losses()
            self._td3_turn = not self._td3_turn


class VirtualConfig(TD3PartsConfig):
    """Section 4.3.4: TD3 learns only inside the learned model."""

    virtual_episodes: int = Field(default=4, ge=1, description="learned-model episodes of the TD3 actor per real MPC episode")
    virtual_start: Literal["reset", "any"] = Field(
        default="reset",
        description="where a learned-model episode starts: a reset state of the real env (its initial state; goals from the task), or any real state in D, mid-episode and validation states included (beyond the paper)",
    )


class Virtual(_WithTD3):
    """Virtual training (section 4.3.4): MPC acts in the real env and its data trains T_phi;
    the TD3 actor acts only in the learned-model env and never sees a real transition.

    A learned-model episode starts, by default (`virtual_start: reset`), from a state the
    real env was reset to (FetchReach's initial state) with a goal drawn from the task's own
    goal distribution, like a real episode; it lasts the real episode length. The harness
    evaluates the TD3 actor in the real env."""

    Config = VirtualConfig

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        starts = self.reset_states if self.config.virtual_start == "reset" else self.data.observations
        self.learned_env = LearnedModelEnv(
            self.model.predict,
            self.task,
            self.env.observation_space,
            self.env.action_space,
            start_states=starts,
            initial_grip=self.initial_grip,
            horizon=self.horizon,
            goal_slice=GOAL_SLICE,
        )
        self.learned_env.np_random, _ = gym.utils.seeding.np_random(self.seed)

    def state_dict(self) -> dict[str, Any]:
        env = self.learned_env
        learned = {"np_random": env.np_random.bit_generator.state, "state": env._state, "goal": env.goal, "t": env._t}
        return {**super().state_dict(), "learned_env": learned}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        env, learned = self.learned_env, state["learned_env"]
        env.np_random.bit_generator.state = learned["np_random"]
        env._state, env.goal, env._t = learned["state"], learned["goal"], learned["t"]

    def _learn_from_virtual_step(self, obs: Obs, action: np.ndarray, next_obs: Obs) -> None:
        self.agent.store(obs, action, next_obs)
        self.env.count_virtual(1)
        if self.agent.ready:
            for _ in range(self.config.td3.updates_per_step):
                self.agent.update(self.agent.sample())

    def virtual_episode(self) -> None:
        self.agent.start_episode()
        explore_episode(self.learned_env, self.agent, self.horizon, self._learn_from_virtual_step)

    def train(self, total_steps: int) -> None:
        self.warmup()
        while True:
            self.safe_point()
            result = self.fit_model()
            if result.accurate:
                for _ in range(self.config.virtual_episodes):
                    self.virtual_episode()
                self.agent.refresh_normalizer()
                self.flush_losses()
            self.mpc_episode()
