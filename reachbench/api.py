"""What an algorithm plugin imports: the one module whose names stay put across releases.

A plugin subclasses `Algorithm` (or `SB3OffPolicyAlgorithm` for an SB3 off-policy method),
declares its params as an `AlgorithmConfig` (`DeviceConfig` when it has networks), and may
compose the reusable model-based parts below. Its tests use `reachbench.testing`.
"""

from reachbench.algorithms.sb3_offpolicy import OffPolicyConfig, SB3OffPolicyAlgorithm
from reachbench.components.learned_env import LearnedModelEnv
from reachbench.components.models import DynamicsModel, ModelTrainer, ModelTrainingConfig, Normalizer, TransitionData
from reachbench.components.planning import GoalCost, Planner, RandomShooting, make_goal_cost
from reachbench.components.planning.mppi import MPPI
from reachbench.components.replay import HindsightRelabeler, ReplayBuffer
from reachbench.components.td3_agent import GoalTD3Agent, TD3AgentConfig
from reachbench.components.td3_learner import TD3Learner, TD3LearnerConfig
from reachbench.core.algorithm import Algorithm, AlgorithmConfig, Observation
from reachbench.core.contract import AlgorithmLog, EpisodeRecord, EvalEpisode, EvalResult, RealEnv
from reachbench.core.devices import DeviceConfig
from reachbench.core.errors import BudgetExhausted, ReachbenchError
from reachbench.envs import EnvSpec, ReachTask, goal_distance

__all__ = [
    # the contract
    "Algorithm",
    "AlgorithmConfig",
    "AlgorithmLog",
    "BudgetExhausted",
    "DeviceConfig",
    "EnvSpec",
    "EpisodeRecord",
    "EvalEpisode",
    "EvalResult",
    "Observation",
    "ReachTask",
    "ReachbenchError",
    "RealEnv",
    "goal_distance",
    # the SB3 off-policy base
    "OffPolicyConfig",
    "SB3OffPolicyAlgorithm",
    # the reusable model-based components
    "DynamicsModel",
    "GoalCost",
    "GoalTD3Agent",
    "HindsightRelabeler",
    "LearnedModelEnv",
    "MPPI",
    "ModelTrainer",
    "ModelTrainingConfig",
    "Normalizer",
    "Planner",
    "RandomShooting",
    "ReplayBuffer",
    "TD3AgentConfig",
    "TD3Learner",
    "TD3LearnerConfig",
    "TransitionData",
    "make_goal_cost",
]
