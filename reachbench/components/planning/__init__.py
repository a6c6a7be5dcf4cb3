"""Planners over a dynamics function: a small interface, random shooting, MPPI (`reachbench.components.planning.mppi`), goal
costs and the tie-break both sampling planners share."""

from reachbench.components.planning.base import Dynamics, Planner
from reachbench.components.planning.costs import GoalCost, make_goal_cost
from reachbench.components.planning.random_shooting import RandomShooting
from reachbench.components.planning.ties import TIE_BREAKS, TieBreak

__all__ = ["TIE_BREAKS", "Dynamics", "GoalCost", "Planner", "RandomShooting", "TieBreak", "make_goal_cost"]
