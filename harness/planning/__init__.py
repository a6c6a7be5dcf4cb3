"""Planners over a dynamics function: a small interface, random shooting and goal costs."""

from harness.planning.base import Dynamics, Planner
from harness.planning.costs import GoalCost, make_goal_cost
from harness.planning.random_shooting import RandomShooting

__all__ = ["Dynamics", "GoalCost", "Planner", "RandomShooting", "make_goal_cost"]
