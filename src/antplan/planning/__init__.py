"""Planning: goals, plan results, the Planner protocol and its backends."""

from antplan.planning.base import Goal, Planner, PlanningEnv, PlanResult, Status
from antplan.planning.registry import default_planner_name, get_planner

__all__ = [
    "Goal",
    "PlanResult",
    "Planner",
    "PlanningEnv",
    "Status",
    "default_planner_name",
    "get_planner",
]
