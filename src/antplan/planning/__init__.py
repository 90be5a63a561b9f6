"""Planning: goals, plan results, the Planner protocol and its backends."""

from antplan.planning.base import Goal, PlanningEnv, PlanResult, Planner, Status

__all__ = ["Goal", "PlanResult", "Planner", "PlanningEnv", "Status"]
