"""The reaching task, independent of the simulator: goals, reward and success.

Every simulator backend delegates to one `ReachTask`, so MuJoCo and PyBullet differ only
in their physics (simulator x task composition, as in panda-gym).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

RewardType = Literal["sparse", "dense"]
GoalMode = Literal["random", "fixed"]

# FetchReach's table top is at z = 0.40 (body table0 at z = 0.2, half-height 0.2).
# The paper's fixed goal lies "on the table, right underneath the initial position of the
# gripper"; 2 cm above the surface keeps it reachable without pressing into the table.
TABLE_TOP_Z = 0.40
FIXED_GOAL_HEIGHT = TABLE_TOP_Z + 0.02


def goal_distance(achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """Euclidean distance over the last axis; works on single goals and batches."""
    return np.linalg.norm(np.asarray(achieved) - np.asarray(desired), axis=-1)


@dataclass(frozen=True)
class ReachTask:
    """Goal sampling, reward and success test of FetchReach.

    The defaults are gymnasium-robotics' FetchReach values: goals uniform in a cube of
    +-0.15 m around the initial grip position, success within 0.05 m, sparse reward
    -1/0, dense reward -distance.
    """

    reward: RewardType = "sparse"
    goal: GoalMode = "random"
    target_range: float = 0.15
    distance_threshold: float = 0.05

    def sample_goal(self, rng: np.random.Generator, initial_grip: np.ndarray) -> np.ndarray:
        initial_grip = np.asarray(initial_grip, dtype=np.float64)[:3]
        if self.goal == "fixed":
            return np.array([initial_grip[0], initial_grip[1], FIXED_GOAL_HEIGHT])
        # Same call as gymnasium-robotics so seeded goals match the upstream env.
        return initial_grip + rng.uniform(-self.target_range, self.target_range, size=3)

    def goal_box(self, initial_grip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        initial_grip = np.asarray(initial_grip, dtype=np.float64)[:3]
        return initial_grip - self.target_range, initial_grip + self.target_range

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> np.ndarray:
        """Vectorised reward: HER calls it on batches of relabelled goals."""
        distance = goal_distance(achieved_goal, desired_goal)
        if self.reward == "sparse":
            return -(distance > self.distance_threshold).astype(np.float32)
        return -distance.astype(np.float32)

    def is_success(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        return (goal_distance(achieved_goal, desired_goal) < self.distance_threshold).astype(np.float32)
