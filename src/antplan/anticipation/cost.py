"""The anticipatory planning cost V_AP(s) = sum_tau P(tau) V*_tau(s) (paper Eq. 3).

``task_costs`` computes the optimal cost V*_tau(s) of every task tau of the environment's
distribution from every given state; ``anticipatory_cost`` weights them with P(tau). The
planner is asked for its cost-matrix capability (one batch call for all states x tasks, e.g.
the blockworld's native planner) and otherwise solves one problem at a time
(:func:`antplan.planning.base.cost_matrix`). ``draw_tasks`` is the one way tasks are drawn
from P(tau).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from antplan.core.domain import Env, State
from antplan.core.errors import AntplanError
from antplan.core.types import Planner
from antplan.planning.base import cost_matrix


def task_probabilities(env: Env) -> np.ndarray:
    """P(tau) for every task, in ``env.tasks`` order: float64 (T,)."""
    if not env.tasks:
        raise AntplanError(f"environment {env.seed}: has no task distribution")
    return np.array([p for _, p in env.tasks], dtype=np.float64)


def draw_tasks(env: Env, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` task indices into ``env.tasks`` drawn i.i.d. from P(tau): int64 (n,).

    The one task draw of the evaluation's sequences and of preparation's rounds; ``n = 0``
    draws nothing and leaves ``rng`` as it was.
    """
    probs = task_probabilities(env)
    return rng.choice(len(env.tasks), size=n, p=probs / probs.sum())


def expected_cost(env: Env, costs: np.ndarray) -> np.ndarray:
    """V_AP from per-task costs ``costs`` (N, T): ``costs @ P`` (Eq. 3), float64 (N,)."""
    return np.asarray(costs, dtype=np.float64) @ task_probabilities(env)


def task_costs(env: Env, states: Sequence[State], planner: Planner | None = None) -> np.ndarray:
    """V*_tau(s) for every state (rows) and task (columns, ``env.tasks`` order): int64 (N, T).

    ``planner=None`` uses the env's domain default backend (``get_planner(domain=env.domain)``,
    the native planner when it is built). Raises :class:`AntplanError` naming the environment,
    task and state if any task is unsolvable (or the planner fails) from a state.
    """
    states = list(states)
    goals = [task.goal() for task, _ in env.tasks]
    if not goals:
        raise AntplanError(f"environment {env.seed}: has no task distribution")
    if planner is None:
        from antplan.planning import get_planner

        planner = get_planner(domain=env.domain)
    costs = cost_matrix(planner, env, states, goals)
    _check_solved(env, costs)
    return costs


def _check_solved(env: Env, costs: np.ndarray) -> None:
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


MIXES = ("ptau", "family")
"""How :func:`draw_sequence` draws a sequence's tasks."""


def draw_sequence(env: Env, rng: np.random.Generator, n: int, mix: str = "ptau") -> np.ndarray:
    """``n`` task indices of one evaluation sequence: int64 (n,).

    ``mix="ptau"``: i.i.d. from P(tau) (:func:`draw_tasks`, the paper's; the same draws).
    ``mix="family"``: the domain's own mix, ``env.sequence_tasks(rng, n)`` (the restaurant:
    the follow-up's 20 service, 3 solid, 5 cleaning, 3 clear, 9 organising per 40, shuffled);
    a domain without one (no method, or it returns None) gets a one-line error.
    """
    if mix == "ptau":
        return draw_tasks(env, rng, n)
    if mix != "family":
        raise AntplanError(f"task mix '{mix}': expected one of {', '.join(MIXES)}")
    method = getattr(env, "sequence_tasks", None)
    drawn = method(rng, n) if method is not None else None
    if drawn is None:
        raise AntplanError(f"task mix 'family': the {env.domain} domain has no family mix")
    return np.asarray(drawn, dtype=np.int64)
