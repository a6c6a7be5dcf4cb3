"""Fitting T_phi on real transitions (squared error of eq. (1)) and its accuracy gate."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field

from reachbench.components.models.data import TransitionData
from reachbench.components.models.dynamics import DynamicsModel

# A validation check counts as an improvement when it beats the best error by this fraction.
_IMPROVEMENT = 0.01


class ModelTrainingConfig(BaseModel):
    """How T_phi is (re)fit and when it counts as accurate."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    learning_rate: float = Field(default=1e-3, gt=0)
    batch_size: int = Field(default=256, gt=0)
    steps: int = Field(default=500, gt=0, description="the most gradient steps per (re)fit; fits warm-start")
    eval_every: int = Field(
        default=50, gt=0, description="gradient steps between validation checks (the training curve's points)"
    )
    patience: int = Field(
        default=2,
        ge=0,
        description="stop a fit once this many validation checks in a row improve the best validation error by less than 1%, and keep the best weights (as mbrl-lib's trainer does); 0: always `steps`",
    )
    gate_threshold: float = Field(
        default=0.1,
        gt=0,
        description="T_phi is accurate when its validation MSE is below this fraction of the MSE of predicting 'no change'",
    )


@dataclass
class FitResult:
    """One (re)fit: the training curve and the validation errors after it.

    `val_error` is the MSE in normalized-change units (the training objective); `val_mse`
    and `no_change_mse` are one-step next-observation MSEs in raw units, of the model and
    of predicting "no change" (s_{t+1} = s_t), on the same held-out transitions, and
    `relative_error` is their ratio: the gate's measure. (FetchReach's observation is in
    metres and metres per step throughout, so raw units weigh its entries alike, while the
    normalized error is dominated by the finger velocities, which are noise for reaching.)
    """

    curve: list[tuple[int, float, float]] = field(default_factory=list)
    train_loss: float = float("nan")
    val_error: float = float("nan")
    val_mse: float = float("nan")
    no_change_mse: float = float("nan")
    relative_error: float = float("nan")
    accurate: bool = False
    samples: int = 0
    val_samples: int = 0
    steps: int = 0

    def record(self) -> dict[str, float]:
        return {
            "train_loss": self.train_loss,
            "val_error": self.val_error,
            "val_mse": self.val_mse,
            "no_change_mse": self.no_change_mse,
            "relative_error": self.relative_error,
            "accurate": float(self.accurate),
            "samples": float(self.samples),
            "val_samples": float(self.val_samples),
            "steps": float(self.steps),
        }


class ModelTrainer:
    """Refits a `DynamicsModel` on all of `TransitionData` with Adam, warm-starting each time.

    :param model: the model to train in place (on its own device: the data is moved there)
    :param config: optimiser settings and gate threshold
    :param seed: seeds minibatch sampling
    """

    def __init__(self, model: DynamicsModel, config: ModelTrainingConfig, seed: int = 0) -> None:
        self.model = model
        self.config = config
        self.optimizer = torch.optim.Adam(model.parameters(), lr=config.learning_rate, fused=True)
        self._rng = np.random.default_rng(seed)

    def state_dict(self) -> dict[str, Any]:
        return {"optimizer": self.optimizer.state_dict(), "rng": self._rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.optimizer.load_state_dict(state["optimizer"])
        self._rng.bit_generator.state = state["rng"]

    def _targets(self, obs: np.ndarray, act: np.ndarray, nxt: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        model = self.model
        device = model.device
        with torch.no_grad():
            inputs = model.normalized_inputs(torch.as_tensor(obs, device=device), torch.as_tensor(act, device=device))
            targets = model.target_norm.normalize(torch.as_tensor(nxt - obs, device=device))
        return inputs, targets

    def fit(self, data: TransitionData) -> FitResult:
        obs, act, nxt = data.split(validation=False)
        v_obs, v_act, v_nxt = data.split(validation=True)
        model, cfg = self.model, self.config
        model.fit_normalizers(obs, act, nxt)
        inputs, targets = self._targets(obs, act, nxt)
        v_inputs, v_targets = self._targets(v_obs, v_act, v_nxt)
        result = FitResult(samples=len(obs), val_samples=len(v_obs))
        ensemble = len(model.members)
        recent: list[float] = []
        best_error, best_state, stale = float("inf"), None, 0
        model.train()
        for step in range(1, cfg.steps + 1):
            # Each member gets its own bootstrap minibatch, so an ensemble's members differ.
            index = torch.as_tensor(
                self._rng.integers(0, len(obs), size=(ensemble, min(cfg.batch_size, len(obs)))), device=model.device
            )
            outputs = torch.stack([m(inputs[i]) for m, i in zip(model.members, index)])
            loss = ((outputs - targets[index]) ** 2).mean()
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            recent.append(float(loss.detach()))
            if step % cfg.eval_every == 0 or step == cfg.steps:
                val_error = self._val_error(v_inputs, v_targets)
                result.curve.append((step, float(np.mean(recent)), val_error))
                recent = []
                if cfg.patience and np.isfinite(val_error):
                    if val_error < best_error * (1.0 - _IMPROVEMENT):
                        best_error, best_state, stale = val_error, copy.deepcopy(model.state_dict()), 0
                    else:
                        stale += 1
                        if stale >= cfg.patience:
                            break
        result.steps = result.curve[-1][0]
        result.train_loss = result.curve[-1][1]
        result.val_error = result.curve[-1][2]
        if best_state is not None and result.val_error > best_error:
            model.load_state_dict(best_state)
            result.val_error = best_error
        model.eval()
        if len(v_obs):
            predicted = model.predict(v_obs, v_act)
            result.val_mse = float(((predicted - v_nxt) ** 2).mean())
            result.no_change_mse = float(((v_obs - v_nxt) ** 2).mean())
            result.relative_error = result.val_mse / max(result.no_change_mse, 1e-12)
        # No held-out data yet: no evidence of accuracy, so the gate stays shut.
        result.accurate = bool(result.relative_error < cfg.gate_threshold)
        return result

    @torch.no_grad()
    def _val_error(self, inputs: torch.Tensor, targets: torch.Tensor) -> float:
        if len(inputs) == 0:
            return float("nan")
        outputs = self.model.member_outputs(inputs).mean(dim=0)
        return float(((outputs - targets) ** 2).mean())
