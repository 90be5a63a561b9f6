"""Asking a planner for a capability, with a plain loop where it lacks one.

Callers never check a planner's name: :func:`solve_many` and :func:`cost_matrix` use the
planner's batch method when its :attr:`~antplan.core.types.Planner.capabilities` say it has
one, and otherwise call ``solve`` once per problem. Either way the answer is the same int64
array of optimal costs, -1 where a goal is unsolvable.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Capability, Goal, Planner, PlanningEnv, PlanResult, Status


def has(planner: Planner, capability: Capability) -> bool:
    """Whether ``planner`` declares ``capability``."""
    return capability in getattr(planner, "capabilities", Capability.SOLVE)


def solve_checked(planner: Planner, env: PlanningEnv, state: Hashable, goal: Goal) -> PlanResult:
    """``planner.solve``, raising :class:`AntplanError` unless the result is SOLVED (with the
    planner's message, e.g. the limit it reached)."""
    result = planner.solve(env, state, goal)
    if not result.solved or result.cost is None:
        message = result.stats.get("message", "")
        raise AntplanError(
            f"environment {getattr(env, 'seed', '?')}: planner {planner.name} returned "
            f"{result.status.value} for goal {goal}" + (f" ({message})" if message else "")
        )
    return result


def _cost(planner: Planner, env: PlanningEnv, state: Hashable, goal: Goal) -> int:
    result = planner.solve(env, state, goal)
    if result.status is Status.UNSOLVABLE:
        return -1
    if not result.solved or result.cost is None:
        message = result.stats.get("message", "")
        raise AntplanError(
            f"environment {getattr(env, 'seed', '?')}: planner {planner.name} returned "
            f"{result.status.value} for goal {goal}" + (f" ({message})" if message else "")
        )
    return int(result.cost)


def solve_many(
    planner: Planner, env: PlanningEnv, state: Hashable, goals: Sequence[Goal]
) -> np.ndarray:
    """Optimal costs of every goal from ``state``: int64 ``(len(goals),)``, -1 if unsolvable."""
    if has(planner, Capability.SOLVE_MANY):
        return np.asarray(planner.solve_many(env, state, list(goals)), dtype=np.int64)
    return np.array([_cost(planner, env, state, g) for g in goals], dtype=np.int64)


def cost_matrix(
    planner: Planner, env: PlanningEnv, states: Sequence[Hashable], goals: Sequence[Goal]
) -> np.ndarray:
    """Optimal costs of every goal from every state: int64 ``(N, G)``, -1 if unsolvable."""
    states, goals = list(states), list(goals)
    if has(planner, Capability.COST_MATRIX):
        out = np.asarray(planner.cost_matrix(env, states, goals), dtype=np.int64)
        if out.shape != (len(states), len(goals)):
            raise AntplanError(
                f"planner {planner.name}: cost_matrix returned shape {out.shape}, "
                f"expected ({len(states)}, {len(goals)})"
            )
        return out
    out = np.empty((len(states), len(goals)), dtype=np.int64)
    for i, state in enumerate(states):
        out[i] = solve_many(planner, env, state, goals)
    return out
