"""The anticipatory planning cost V_AP(s) = sum_tau P(tau) V*_tau(s) (paper Eq. 3).

``task_costs`` computes the optimal cost V*_tau(s) of every task tau of the environment's
distribution from every given state; ``anticipatory_cost`` weights them with P(tau). Without an
explicit planner the native batch API (one GIL-free call for all states x tasks) is used when the
extension imports, otherwise the registry's default planner in a loop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Planner
from antplan.domains.blockworld.world import Env, State


def task_probabilities(env: Env) -> np.ndarray:
    """P(tau) for every task, in ``env.tasks`` order."""
    if not env.tasks:
        raise AntplanError(f"environment {env.seed}: has no task distribution")
    return np.array([p for _, p in env.tasks], dtype=np.float64)


def expected_cost(env: Env, costs: np.ndarray) -> np.ndarray:
    """V_AP from per-task costs ``costs`` (N, T): ``costs @ P`` (Eq. 3), float64 (N,)."""
    return np.asarray(costs, dtype=np.float64) @ task_probabilities(env)


def _native_cost_matrix():
    """``antplan.domains.blockworld.planners.native.cost_matrix`` if the module and its extension import, else None."""
    try:
        from antplan.domains.blockworld.planners.native import cost_matrix, native_module

        native_module()  # the module imports without a build; this raises without one
    except (ImportError, AntplanError):
        return None
    return cost_matrix


def task_costs(env: Env, states: Sequence[State], planner: Planner | None = None) -> np.ndarray:
    """V*_tau(s) for every state (rows) and task (columns, ``env.tasks`` order): int64 (N, T).

    ``planner=None`` uses :func:`antplan.domains.blockworld.planners.native.cost_matrix` when it imports, else
    ``get_planner()`` solving one problem at a time; a given planner's ``solve`` is looped over.
    Raises :class:`AntplanError` if any task is unsolvable (or the planner fails) from a state.
    """
    states = list(states)
    goals = [task.goal() for task, _ in env.tasks]
    if not goals:
        raise AntplanError(f"environment {env.seed}: has no task distribution")
    if planner is None:
        cost_matrix = _native_cost_matrix()
        if cost_matrix is not None:
            costs = np.asarray(cost_matrix(env, states, goals), dtype=np.int64)
            if costs.shape != (len(states), len(goals)):
                raise AntplanError(
                    f"native cost_matrix returned shape {costs.shape}, "
                    f"expected ({len(states)}, {len(goals)})"
                )
            _check_solved(env, states, costs)
            return costs
        from antplan.planning import get_planner

        planner = get_planner()
    costs = np.empty((len(states), len(goals)), dtype=np.int64)
    for i, state in enumerate(states):
        for j, goal in enumerate(goals):
            result = planner.solve(env, state, goal)
            if not result.solved or result.cost is None:
                raise AntplanError(
                    f"environment {env.seed}: task '{env.tasks[j][0]}' from state {i}: "
                    f"planner {getattr(planner, 'name', planner)} returned {result.status.value}"
                )
            costs[i, j] = result.cost
    return costs


def _check_solved(env: Env, states: Sequence[State], costs: np.ndarray) -> None:
    bad = np.argwhere(costs < 0)
    if len(bad):
        i, j = (int(x) for x in bad[0])
        raise AntplanError(
            f"environment {env.seed}: task '{env.tasks[j][0]}' is unsolvable from state {i} "
            f"({len(bad)} unsolvable problems in all)"
        )


def anticipatory_cost(
    env: Env, states: Sequence[State], planner: Planner | None = None
) -> np.ndarray:
    """V_AP(s) = sum_tau P(tau) V*_tau(s) for every state (Eq. 3): float64 (N,)."""
    return expected_cost(env, task_costs(env, states, planner))
