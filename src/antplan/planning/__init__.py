"""Planning: Fast Downward, the simulator, the backend registry and capability dispatch."""

from antplan.core.types import Capability, Goal, Planner, PlanningEnv, PlanResult, Status
from antplan.planning.base import cost_matrix, solve_checked, solve_many
from antplan.planning.registry import default_planner_name, get_planner

__all__ = [
    "Capability",
    "Goal",
    "PlanResult",
    "Planner",
    "PlanningEnv",
    "Status",
    "cost_matrix",
    "default_planner_name",
    "get_planner",
    "solve_checked",
    "solve_many",
]
