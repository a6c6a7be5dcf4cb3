"""A compact goal-conditioned TD3 learner (UVFA inputs: observation || goal) in torch.

It owns the networks and the optimisers and nothing else: where transitions come from
(real replay, relabelled replay, model rollouts) is the caller's business; `update` takes
a batch of (obs, goal, action, reward, next_obs).

The update is TD3's, computed with as few torch calls as a CPU thread needs: both critics
(and both target critics) are one `BatchedMLP`, Adam is the fused kernel, and the target
networks move by one foreach lerp. Their weights start from the same per-network
initialisation as separate `nn.Linear` stacks, so seeds draw the same networks.

On `device` (cpu by default) live the networks, the optimisers' state and the input
normaliser; numpy batches are moved there on the way in and actions come back as numpy.
The networks are drawn on the CPU and then moved, so a seed draws the same initial
weights on every device.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from pydantic import Field
from torch import nn

from reachbench.components.models.batched import BatchedMLP
from reachbench.components.models.dynamics import mlp
from reachbench.components.models.normalizer import Normalizer
from reachbench.core.algorithm import ConfigPart

# Normalized inputs are clipped like HER's baselines: rare extreme values do not dominate.
_INPUT_CLIP = 5.0


class TD3UpdateRule(ConfigPart):
    """Network sizes and TD3's update rule (Fujimoto et al., 2018), declared once: the `td3`
    part of the model-based configs, and mixed into the configs that are TD3 alone."""

    net_arch: list[int] = Field(default=[256, 256], min_length=1)
    learning_rate: float = Field(default=1e-3, gt=0)
    gamma: float = Field(default=0.95, gt=0, le=1)
    tau: float = Field(default=0.05, gt=0, le=1)
    policy_delay: int = Field(default=2, gt=0)
    target_policy_noise: float = Field(default=0.2, ge=0)
    target_noise_clip: float = Field(default=0.5, ge=0)
    action_l2: float = Field(default=0.0, ge=0, description="penalty on the actor's squared actions")

    def update_rule(self) -> TD3LearnerConfig:
        """These fields alone, as the learner's config."""
        return TD3LearnerConfig(**self.model_dump(include=set(TD3UpdateRule.model_fields)))


class TD3LearnerConfig(TD3UpdateRule):
    clip_target: bool = Field(default=True, description="clip TD targets to the range returns can take")


class TD3Learner:
    """Actor, twin critics, their target copies, delayed policy updates and target smoothing.

    :param obs_dim: observation size
    :param goal_dim: goal size
    :param act_dim: action size (actions in [-1, 1])
    :param config: hyperparameters
    :param reward_range: (min, max) one-step reward, for clipping targets
    :param device: where the networks run (a resolved torch device; see `reachbench.core.devices`)
    """

    def __init__(
        self,
        obs_dim: int,
        goal_dim: int,
        act_dim: int,
        config: TD3LearnerConfig,
        reward_range: tuple[float, float] = (-1.0, 0.0),
        device: torch.device | str = "cpu",
    ) -> None:
        self.config = config
        self.act_dim = act_dim
        self.device = torch.device(device)
        inputs = obs_dim + goal_dim
        # `.to` is a no-op on the CPU; elsewhere it moves the CPU-drawn initial weights.
        self.actor = nn.Sequential(mlp(inputs, act_dim, config.net_arch), nn.Tanh()).to(self.device)
        self.critics = BatchedMLP([mlp(inputs + act_dim, 1, config.net_arch) for _ in range(2)]).to(self.device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critics_target = copy.deepcopy(self.critics)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=config.learning_rate, fused=True)
        self.critic_optimizer = torch.optim.Adam(self.critics.parameters(), lr=config.learning_rate, fused=True)
        self._online = [*self.actor.parameters(), *self.critics.parameters()]
        self._targets = [*self.actor_target.parameters(), *self.critics_target.parameters()]
        self.input_norm = Normalizer(inputs, device=self.device)
        horizon = 1.0 / (1.0 - config.gamma) if config.gamma < 1 else float("inf")
        self.q_range = (min(0.0, reward_range[0] * horizon), max(0.0, reward_range[1] * horizon))
        self.updates = 0

    _MODULES = ("actor", "critics", "actor_target", "critics_target", "actor_optimizer", "critic_optimizer")

    def state_dict(self) -> dict[str, Any]:
        """Networks, target networks, optimisers, input normaliser and update count."""
        state: dict[str, Any] = {name: getattr(self, name).state_dict() for name in self._MODULES}
        return {**state, "input_norm": self.input_norm.state_dict(), "updates": self.updates}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        # In place: the foreach target update holds the parameters themselves.
        for name in self._MODULES:
            getattr(self, name).load_state_dict(state[name])
        self.input_norm.load_state_dict(state["input_norm"])
        self.updates = state["updates"]

    def fit_normalizer(self, obs: np.ndarray, goal: np.ndarray) -> None:
        self.input_norm.fit(np.concatenate([obs, goal], axis=-1))

    def _inputs(self, obs: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        return self.input_norm.normalize(torch.cat([obs, goal], dim=-1)).clamp(-_INPUT_CLIP, _INPUT_CLIP)

    def _tensor(self, values: np.ndarray) -> torch.Tensor:
        # float32 numpy arrays on the CPU become tensors without a copy.
        return torch.as_tensor(values, dtype=torch.float32, device=self.device)

    @torch.no_grad()
    def act_tensor(self, obs: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """Deterministic actions for a batch of tensors on `device` (a planner's prior)."""
        return self.actor(self._inputs(obs, goal))

    @torch.no_grad()
    def act(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Deterministic actions for a batch (numpy)."""
        # `.cpu()` returns the tensor itself on the CPU: no copy there.
        return self.act_tensor(self._tensor(obs), self._tensor(goal)).cpu().numpy()

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One TD3 gradient step on `batch`; returns its losses (actor loss on delayed steps)."""
        c = self.config
        t = {k: self._tensor(batch[k]) for k in ("obs", "goal", "action", "reward", "next_obs")}
        x = self._inputs(t["obs"], t["goal"])
        x_next = self._inputs(t["next_obs"], t["goal"])
        with torch.no_grad():
            noise = (torch.randn_like(t["action"]) * c.target_policy_noise).clamp(-c.target_noise_clip, c.target_noise_clip)
            next_action = (self.actor_target(x_next) + noise).clamp(-1.0, 1.0)
            next_q = self.critics_target(torch.cat([x_next, next_action], dim=-1)).squeeze(-1).min(dim=0).values
            # Episodes never terminate in reaching (time limits only), so every target bootstraps.
            target = t["reward"] + c.gamma * next_q
            if c.clip_target:
                target = target.clamp(*self.q_range)
        q = self.critics(torch.cat([x, t["action"]], dim=-1)).squeeze(-1)
        # The sum over both critics of each one's mean squared error, as in TD3.
        critic_loss = ((q - target) ** 2).mean(dim=1).sum()
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()
        losses = {"critic_loss": float(critic_loss.detach())}
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            action = self.actor(x)
            actor_loss = -self.critics.member(0, torch.cat([x, action], dim=-1)).mean() + c.action_l2 * (action**2).mean()
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
            losses["actor_loss"] = float(actor_loss.detach())
            with torch.no_grad():
                torch._foreach_lerp_(self._targets, self._online, c.tau)
        return losses
