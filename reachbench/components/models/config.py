"""The config part of T_phi: its size, how it is fit, and its accuracy gate."""

from __future__ import annotations

from pydantic import Field

from reachbench.components.models.training import ModelTrainingConfig
from reachbench.core.algorithm import ConfigPart


class DynamicsModelConfig(ConfigPart):
    """T_phi's size and how it is fit: the part every algorithm with a learned model has (its
    params are written flat, as the aliases say)."""

    hidden: list[int] = Field(default=[200, 200], min_length=1, alias="model_hidden", description="T_phi's hidden layers")
    ensemble: int = Field(default=1, gt=0, description="T_phi members (predictions averaged)")
    learning_rate: float = Field(default=1e-3, gt=0, alias="model_learning_rate")
    batch_size: int = Field(default=256, gt=0, alias="model_batch_size")
    steps: int = Field(
        default=500, gt=0, alias="model_steps", description="the most gradient steps per refit of T_phi (warm-started)"
    )
    val_fraction: float = Field(default=0.1, gt=0, lt=1, description="real transitions held out to validate T_phi")


class GatedModelConfig(DynamicsModelConfig):
    """T_phi refit again and again, with early stopping and the accuracy gate of virtual updates."""

    patience: int = Field(
        default=2,
        ge=0,
        alias="model_patience",
        description="a refit stops after this many validation checks (every 50 steps) in a row without a 1% improvement, keeping the best weights; 0: always model_steps",
    )
    gate_threshold: float = Field(
        default=0.1, gt=0, description="'T_phi accurate' when its validation MSE is below this fraction of predicting 'no change'"
    )

    def training(self) -> ModelTrainingConfig:
        return ModelTrainingConfig(
            learning_rate=self.learning_rate,
            batch_size=self.batch_size,
            steps=self.steps,
            patience=self.patience,
            gate_threshold=self.gate_threshold,
        )
