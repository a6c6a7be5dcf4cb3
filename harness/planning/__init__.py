"""Planners over a dynamics function: a small interface, random shooting, MPPI (`harness.planning.mppi`), goal
costs and the tie-break both sampling planners share."""

from harness.planning.base import Dynamics, Planner
from harness.planning.costs import GoalCost, make_goal_cost
from harness.planning.random_shooting import RandomShooting
from harness.planning.ties import TIE_BREAKS, TieBreak

__all__ = ["TIE_BREAKS", "Dynamics", "GoalCost", "Planner", "RandomShooting", "TieBreak", "make_goal_cost"]
