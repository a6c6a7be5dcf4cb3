"""The fast TD3 update (batched twin critics, fused Adam, foreach target updates) computes
what the plain per-network TD3 update computes, from the same initial networks."""

import copy

import numpy as np
import pytest
import torch
from torch import nn

from reachbench.components.models.batched import BatchedMLP
from reachbench.components.models.dynamics import mlp
from reachbench.components.td3_learner import TD3Learner, TD3LearnerConfig


def _batch(rng: np.random.Generator, n: int = 64) -> dict[str, np.ndarray]:
    return {
        "obs": rng.standard_normal((n, 10)).astype(np.float32),
        "goal": rng.standard_normal((n, 3)).astype(np.float32),
        "action": rng.uniform(-1, 1, (n, 4)).astype(np.float32),
        "reward": -(rng.random(n) < 0.7).astype(np.float32),
        "next_obs": rng.standard_normal((n, 10)).astype(np.float32),
    }


class _PlainTD3:
    """TD3 as the textbook writes it: two critic networks, Adam, a loop for the targets."""

    def __init__(self, learner: TD3Learner) -> None:
        c = self.config = learner.config
        self.learner = learner
        self.actor = copy.deepcopy(learner.actor)
        self.critics = nn.ModuleList(mlp(17, 1, c.net_arch) for _ in range(2))
        with torch.no_grad():
            for k, critic in enumerate(self.critics):
                linears = [layer for layer in critic if isinstance(layer, nn.Linear)]
                for layer, weight, bias in zip(linears, learner.critics.weights, learner.critics.biases):
                    layer.weight.copy_(weight[k].T)
                    layer.bias.copy_(bias[k, 0])
        self.actor_target, self.critics_target = copy.deepcopy(self.actor), copy.deepcopy(self.critics)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=c.learning_rate, foreach=False)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=c.learning_rate, foreach=False)
        self.updates = 0

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        c, t = self.config, {k: torch.as_tensor(v) for k, v in batch.items()}
        x, x_next = self.learner._inputs(t["obs"], t["goal"]), self.learner._inputs(t["next_obs"], t["goal"])
        q = lambda net, s, a: net(torch.cat([s, a], -1)).squeeze(-1)  # noqa: E731
        with torch.no_grad():
            noise = (torch.randn_like(t["action"]) * c.target_policy_noise).clamp(-c.target_noise_clip, c.target_noise_clip)
            next_action = (self.actor_target(x_next) + noise).clamp(-1, 1)
            target = (t["reward"] + c.gamma * torch.min(*(q(n, x_next, next_action) for n in self.critics_target))).clamp(
                *self.learner.q_range
            )
        critic_loss = sum(((q(n, x, t["action"]) - target) ** 2).mean() for n in self.critics)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        losses = {"critic_loss": float(critic_loss.detach())}
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            actor_loss = -q(self.critics[0], x, self.actor(x)).mean()
            self.actor_opt.zero_grad()
            actor_loss.backward()
            self.actor_opt.step()
            losses["actor_loss"] = float(actor_loss.detach())
            with torch.no_grad():
                for net, target_net in ((self.actor, self.actor_target), (self.critics, self.critics_target)):
                    for p, p_target in zip(net.parameters(), target_net.parameters()):
                        p_target.mul_(1 - c.tau).add_(p, alpha=c.tau)
        return losses


def test_twin_critics_start_from_the_same_draws_as_two_separate_networks():
    torch.manual_seed(3)
    learner = TD3Learner(10, 3, 4, TD3LearnerConfig(net_arch=[32, 32]))
    torch.manual_seed(3)
    actor = mlp(13, 4, [32, 32])
    critics = [mlp(17, 1, [32, 32]) for _ in range(2)]
    assert all(torch.equal(a, b) for a, b in zip(actor.parameters(), learner.actor[0].parameters()))
    for k, critic in enumerate(critics):
        linears = [layer for layer in critic if isinstance(layer, nn.Linear)]
        for layer, weight, bias in zip(linears, learner.critics.weights, learner.critics.biases):
            assert torch.equal(layer.weight.T, weight[k]) and torch.equal(layer.bias, bias[k, 0])
    x = torch.randn(5, 17)
    assert torch.allclose(learner.critics(x)[1], critics[1](x), atol=1e-6)
    assert torch.allclose(learner.critics.member(0, x), critics[0](x), atol=1e-6)


def test_fast_update_matches_the_plain_update_over_many_steps():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    learner = TD3Learner(10, 3, 4, TD3LearnerConfig(net_arch=[64, 64]))
    batches = [_batch(rng) for _ in range(40)]
    learner.fit_normalizer(np.concatenate([b["obs"] for b in batches]), np.concatenate([b["goal"] for b in batches]))
    plain = _PlainTD3(learner)
    for batch in batches:
        state = torch.get_rng_state()
        fast_losses = learner.update(batch)
        torch.set_rng_state(state)  # the same target-smoothing noise on both sides
        plain_losses = plain.update(batch)
        assert fast_losses.keys() == plain_losses.keys()
        for key in fast_losses:
            assert fast_losses[key] == pytest.approx(plain_losses[key], rel=1e-4, abs=1e-6)
    probe = torch.randn(100, 13)
    assert torch.allclose(learner.actor(probe), plain.actor(probe), atol=1e-4)
    assert torch.allclose(learner.actor_target(probe), plain.actor_target(probe), atol=1e-4)
    sa = torch.randn(100, 17)
    assert torch.allclose(learner.critics_target(sa)[0], plain.critics_target[0](sa), atol=1e-4)
    assert torch.allclose(learner.critics(sa)[1], plain.critics[1](sa), atol=1e-4)


def test_batched_mlp_refuses_members_of_different_shapes():
    with pytest.raises(ValueError, match="different layer shapes"):
        BatchedMLP([mlp(4, 1, [8]), mlp(4, 1, [16])])
