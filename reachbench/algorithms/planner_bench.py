"""The planner benchmark: one planner alone on a frozen learned model (claims C15 and C16a).

`train` collects `data_steps` real steps of uniformly random actions, fits T_phi once on
them, optionally trains a TD3 actor offline on the same data (HER relabelling), and then
freezes everything; `predict` is the planner alone (MPPI or random shooting) on the frozen
T_phi, and the harness's final evaluation is the benchmark's number. Nothing of the
planner's config touches the data or the fit: every random stream of the data, the model
and TD3 is derived from the run seed alone, so runs that differ only in the planner or its
sample count plan on the same T_phi fit on the same data.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import torch
from pydantic import Field, model_validator

from reachbench.components.env_info import episode_limit
from reachbench.components.models import DynamicsModel, FitResult, ModelTrainer, ModelTrainingConfig, TransitionData
from reachbench.components.models.config import DynamicsModelConfig
from reachbench.components.planning import Planner, RandomShooting, TieBreak, make_goal_cost
from reachbench.components.planning.mppi import MPPI
from reachbench.components.replay import HindsightRelabeler, ReplayBuffer
from reachbench.components.td3_learner import TD3Learner, TD3UpdateRule
from reachbench.core.algorithm import Algorithm, AlgorithmConfig, Observation
from reachbench.core.devices import DeviceConfig, resolve
from reachbench.core.errors import ReachbenchError

# FetchReach's achieved goal is the grip position, the observation's first three entries.
GOAL_SLICE = slice(0, 3)
# Separate random streams per purpose, each a function of the run seed only.
_DATA_STREAM, _MODEL_STREAM, _TD3_STREAM, _PLANNER_STREAM = 1, 2, 3, 4
_TD3_LOG_EVERY = 500  # offline TD3 updates per /losses record


def _stream_seed(seed: int, stream: int) -> int:
    return int(np.random.SeedSequence(entropy=seed, spawn_key=(stream,)).generate_state(1)[0])


class PlannerBenchConfig(DeviceConfig, TD3UpdateRule):
    """Planner, its samples and prior, the real data, T_phi (`model`, fit once) and the offline TD3 prior."""

    model: DynamicsModelConfig = DynamicsModelConfig(steps=2000)

    planner: Literal["mppi", "random-shooting"] = Field(default="mppi", description="the planner benchmarked")
    samples: int = Field(
        default=256, gt=0, description="MPPI's K perturbed sequences or random shooting's N candidates, per step"
    )
    prior: Literal["zero", "td3"] = Field(
        default="zero", description="MPPI only: what seeds and extends the nominal sequence (td3: the offline TD3 actor)"
    )
    tie_break: TieBreak = Field(
        default="distance",
        description="sparse-cost ties: the summed predicted distance decides among sequences tied at the lowest cost (none: off)",
    )
    plan_horizon: int = Field(default=10, gt=0, description="H, planning horizon")
    temperature: float = Field(default=0.1, gt=0, description="MPPI: lambda of exp(-(S - min S) / lambda)")
    noise_std: float = Field(default=0.5, gt=0, description="MPPI: sigma of the perturbations")
    iterations: int = Field(default=1, gt=0, description="MPPI: weighted updates per real step")
    cost_shaping: float = Field(default=0.0, ge=0, description="sparse reward: weight of the distance added to the planning cost")
    data_steps: int = Field(
        default=2000, gt=0, description="real random-action steps collected before T_phi is fit (set budget.steps to this)"
    )
    td3_updates: int = Field(default=0, ge=0, description="offline TD3 + HER updates on the real data (prior: td3 needs some)")
    batch_size: int = Field(default=256, gt=0, description="TD3 minibatch")
    n_sampled_goal: int = Field(default=4, gt=0, description="HER: relabelled goals per transition")

    @model_validator(mode="after")
    def _prior_fits_planner(self) -> PlannerBenchConfig:
        if self.prior == "td3" and self.planner != "mppi":
            raise ValueError(
                "prior 'td3' seeds MPPI's nominal sequence; random shooting has no prior (use prior: zero or planner: mppi)"
            )
        if self.prior == "td3" and self.td3_updates == 0:
            raise ValueError("prior 'td3' needs a trained actor: set td3_updates > 0")
        return self


class PlannerBench(Algorithm):
    """Random real data -> T_phi fit once (-> offline TD3 prior) -> frozen; `predict` is
    the planner on the frozen model. Before `train` has fit T_phi there is no model to plan
    on and `predict` keeps the arm still (zero action): the start evaluation's baseline."""

    Config: ClassVar[type[AlgorithmConfig]] = PlannerBenchConfig
    default_actor = "random"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        c: PlannerBenchConfig = self.config
        env = self.env.unwrapped
        self.task = env.task
        self.horizon = episode_limit(self.env)
        self.obs_dim = self.env.observation_space["observation"].shape[0]
        self.goal_dim = self.env.observation_space["desired_goal"].shape[0]
        self.act_dim = self.env.action_space.shape[0]
        self.device = resolve(c.device)
        self.data = TransitionData(self.obs_dim, self.act_dim, c.model.val_fraction, seed=_stream_seed(self.seed, _DATA_STREAM))
        self.replay = ReplayBuffer(self.obs_dim, self.act_dim, self.goal_dim, capacity=c.data_steps)
        with torch.random.fork_rng():
            torch.manual_seed(_stream_seed(self.seed, _MODEL_STREAM))
            self.model = DynamicsModel(self.obs_dim, self.act_dim, c.model.hidden, c.model.ensemble, device=self.device)
        self.trainer = ModelTrainer(
            self.model,
            ModelTrainingConfig(
                learning_rate=c.model.learning_rate, batch_size=c.model.batch_size, steps=c.model.steps, patience=0
            ),
            seed=_stream_seed(self.seed, _MODEL_STREAM),
        )
        self.fit_result: FitResult | None = None
        self.td3: TD3Learner | None = None
        self.planner: Planner | None = None  # built once everything is frozen
        self._planned_steps = 0
        self._last_goals: np.ndarray | None = None
        self._data_rng = np.random.default_rng(_stream_seed(self.seed, _DATA_STREAM))

    # ---- snapshots: taken between the random episodes of the data collection ----------
    def state_dict(self) -> dict[str, Any]:
        # Safe points come only before T_phi is fit: the fit, the offline TD3 and the planner
        # are built afresh from what is saved here.
        return {
            "data": self.data.state_dict(),
            "replay": self.replay.state_dict(),
            "data_rng": self._data_rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.data.load_state_dict(state["data"])
        self.replay.load_state_dict(state["replay"])
        self._data_rng.bit_generator.state = state["data_rng"]

    # ---- train: data, T_phi, TD3, freeze ----------------------------------------------
    def train(self, total_steps: int) -> None:
        c: PlannerBenchConfig = self.config
        if total_steps < c.data_steps:
            raise ReachbenchError(
                f"planner-bench: the budget allows {total_steps} real steps but data_steps is {c.data_steps}; "
                f"set budget.steps to data_steps"
            )
        self.collect_random_data()
        self.fit_model()
        if c.prior == "td3":
            self.train_td3_offline()
        self.planner = self.make_planner()

    def collect_random_data(self) -> None:
        """`data_steps` real steps of uniform random actions into D (and TD3's replay)."""
        rng = self._data_rng
        self.env.actor = "random"
        while len(self.data) < self.config.data_steps:
            self.safe_point()
            obs, _ = self.env.reset()
            self.replay.start_episode()
            for _ in range(self.horizon):
                action = rng.uniform(-1.0, 1.0, size=self.act_dim).astype(np.float32)
                next_obs, _, terminated, truncated, _ = self.env.step(action)
                self.data.add(obs["observation"], action, next_obs["observation"])
                self.replay.add(
                    obs["observation"],
                    action,
                    next_obs["observation"],
                    obs["desired_goal"],
                    obs["achieved_goal"],
                    next_obs["achieved_goal"],
                )
                obs = next_obs
                if terminated or truncated or len(self.data) >= self.config.data_steps:
                    break

    def fit_model(self) -> None:
        result = self.trainer.fit(self.data)
        for step, train_loss, val_loss in result.curve:
            self.log.model(fit=1, iteration=step, curve_train_loss=train_loss, curve_val_error=val_loss)
        self.log.model(fit=1, **result.record())
        self.model.requires_grad_(False)
        self.fit_result = result

    def train_td3_offline(self) -> None:
        """`td3_updates` TD3 updates on the real random data, HER-relabelled (future strategy)."""
        c: PlannerBenchConfig = self.config
        rng = np.random.default_rng(_stream_seed(self.seed, _TD3_STREAM))
        with torch.random.fork_rng():
            torch.manual_seed(_stream_seed(self.seed, _TD3_STREAM))
            low = -1.0 if self.task.reward == "sparse" else -2.0
            td3 = TD3Learner(
                self.obs_dim, self.goal_dim, self.act_dim, c.update_rule(), reward_range=(low, 0.0), device=self.device
            )
            everything = self.replay.gather(np.arange(len(self.replay)))
            td3.fit_normalizer(everything["obs"], everything["goal"])
            relabel = HindsightRelabeler(c.n_sampled_goal)
            losses: list[dict[str, float]] = []
            for update in range(1, c.td3_updates + 1):
                losses.append(td3.update(self.replay.sample(c.batch_size, rng, self.task.compute_reward, relabel)))
                if update % _TD3_LOG_EVERY == 0 or update == c.td3_updates:
                    keys = {k for record in losses for k in record}
                    self.log.losses(**{k: float(np.mean([r[k] for r in losses if k in r])) for k in keys}, updates=float(update))
                    losses = []
        for net in (td3.actor, td3.critics):
            net.requires_grad_(False)
        self.td3 = td3

    def _td3_prior(self, states: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        assert self.td3 is not None
        # Tensor to tensor on the planner's device: no round trip through numpy.
        return self.td3.act_tensor(states, goals)

    def make_planner(self) -> Planner:
        c: PlannerBenchConfig = self.config
        cost = make_goal_cost(self.task, c.cost_shaping)
        seed = _stream_seed(self.seed, _PLANNER_STREAM)
        if c.planner == "random-shooting":
            return RandomShooting(
                self.model,
                cost,
                self.act_dim,
                candidates=c.samples,
                horizon=c.plan_horizon,
                goal_slice=GOAL_SLICE,
                seed=seed,
                tie_break=c.tie_break,
                device=self.device,
            )
        return MPPI(
            self.model,
            cost,
            self.act_dim,
            samples=c.samples,
            horizon=c.plan_horizon,
            temperature=c.temperature,
            noise_std=c.noise_std,
            iterations=c.iterations,
            prior=self._td3_prior if c.prior == "td3" else None,
            goal_slice=GOAL_SLICE,
            seed=seed,
            tie_break=c.tie_break,
            device=self.device,
        )

    # ---- predict: the planner on the frozen model ---------------------------------------
    def predict(self, observation: Observation) -> np.ndarray:
        obs, goals = observation["observation"], observation["desired_goal"]
        if self.planner is None:
            return np.zeros((len(obs), self.act_dim), dtype=np.float32)
        # The harness evaluates one full-length episode per goal, all in lockstep, so an
        # episode starts every `horizon` calls or when the goals change: MPPI's warm-started
        # sequence must not carry over from one episode to the next.
        if self._planned_steps % self.horizon == 0 or self._last_goals is None or not np.array_equal(goals, self._last_goals):
            self.planner.reset(len(obs))
            self._planned_steps = 0
        self._planned_steps += 1
        self._last_goals = np.array(goals, copy=True)
        return self.planner.plan(obs, goals)
