"""Planning costs from the task's own reward, on predicted achieved goals."""

from __future__ import annotations

from collections.abc import Callable

import torch

from reachbench.envs.task import ReachTask

#: (achieved goals (..., G), desired goals (..., G)) -> cost (...); lower is better.
GoalCost = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def make_goal_cost(task: ReachTask, shaping: float = 0.0) -> GoalCost:
    """The negative of `task`'s reward as a torch function: the distance for dense reward,
    1 for each step outside the success radius for sparse reward, plus `shaping` times the
    distance (an optional dense hint for sparse planning; 0 keeps the task's reward)."""
    threshold = task.distance_threshold
    sparse = task.reward == "sparse"

    def cost(achieved: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        distance = torch.linalg.vector_norm(achieved - goal, dim=-1)
        if not sparse:
            return distance
        miss = (distance > threshold).to(distance.dtype)
        return miss + shaping * distance if shaping else miss

    return cost
