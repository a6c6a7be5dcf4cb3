"""Learned dynamics models: normalizer, transition data with a held-out split, the MLP
(ensemble) T_phi, its training (the paper's eq. (1)) and the accuracy gate of Alg. 2."""

from reachbench.components.models.data import TransitionData
from reachbench.components.models.dynamics import DynamicsModel
from reachbench.components.models.normalizer import Normalizer
from reachbench.components.models.training import FitResult, ModelTrainer, ModelTrainingConfig

__all__ = ["DynamicsModel", "FitResult", "ModelTrainer", "ModelTrainingConfig", "Normalizer", "TransitionData"]
