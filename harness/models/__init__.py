"""Learned dynamics models: normalizer, transition data with a held-out split, the MLP
(ensemble) T_phi, its training (the paper's eq. (1)) and the accuracy gate of Alg. 2."""

from harness.models.data import TransitionData
from harness.models.dynamics import DynamicsModel
from harness.models.normalizer import Normalizer
from harness.models.training import FitResult, ModelTrainer, ModelTrainingConfig

__all__ = ["DynamicsModel", "FitResult", "ModelTrainer", "ModelTrainingConfig", "Normalizer", "TransitionData"]
