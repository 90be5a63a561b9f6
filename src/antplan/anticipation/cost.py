"""The anticipatory planning cost V_AP(s) = sum_tau P(tau) V*_tau(s) (paper Eq. 3).

``task_costs`` computes the optimal cost V*_tau(s) of every task tau of the environment's
distribution from every given state; ``anticipatory_cost`` weights them with P(tau). The
planner is asked for its cost-matrix capability (one batch call for all states x tasks, e.g.
the blockworld's native planner) and otherwise solves one problem at a time
(:func:`antplan.planning.base.cost_matrix`). ``draw_tasks`` is the one way tasks are drawn
from P(tau).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence

import numpy as np

from antplan.core.domain import Env, State
from antplan.core.errors import AntplanError
from antplan.core.types import Goal, Planner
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
    """V_AP from per-task costs ``costs`` (N, T): sum_tau P(tau) cost (Eq. 3), float64 (N,).

    Each row is summed in task order, one IEEE product and one addition per task (a loop over
    columns, elementwise over rows), so a state's V_AP has the same bits whatever batch it is
    computed in and on any machine; ``costs @ P`` would leave the order to the BLAS library,
    which may change it with the batch's shape or the CPU. Native code that computes V_AP must
    sum in this order too.
    """
    weights = task_weights(env)
    c = costs if isinstance(costs, np.ndarray) else np.asarray(costs, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != len(weights):
        raise AntplanError(
            f"environment {env.seed}: expected task costs of shape (N, {len(weights)}), got "
            f"{c.shape}"
        )
    if c.shape[0] <= _FEW_ROWS:  # the same IEEE operations on Python floats: no array overhead
        rows = c.astype(np.float64).tolist()
        return np.array([_row_sum(row, weights) for row in rows], dtype=np.float64)
    c = c.astype(np.float64, copy=False)
    out = np.zeros(c.shape[0], dtype=np.float64)
    for j, p in enumerate(weights):
        out += c[:, j] * p
    return out


_FEW_ROWS = 4
_WEIGHTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def task_weights(env: Env) -> list[float]:
    """P(tau) as a list of Python floats, in ``env.tasks`` order (built once per environment;
    what :func:`expected_cost` and :func:`row_value` multiply by)."""
    weights = _WEIGHTS.get(env)
    if weights is None or len(weights) != len(env.tasks):
        weights = [float(p) for _, p in env.tasks]
        if not weights:
            raise AntplanError(f"environment {env.seed}: has no task distribution")
        _WEIGHTS[env] = weights
    return weights


def row_value(env: Env, row: np.ndarray) -> float:
    """:func:`expected_cost` of one row of task costs (the same bits), without the arrays."""
    return _row_sum(row.tolist(), task_weights(env))


def _row_sum(row: list[float], weights: list[float]) -> float:
    acc = 0.0
    for c, p in zip(row, weights, strict=True):
        acc += c * p
    return acc


_GOALS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def task_goals(env: Env) -> tuple[Goal, ...]:
    """The goal of every task of ``env``'s distribution, in ``env.tasks`` order: one tuple per
    environment, built once (the exact V_AP asks for them at every call; a planner may cache
    what it compiles from it by identity)."""
    goals = _GOALS.get(env)
    if goals is None or len(goals) != len(env.tasks):
        goals = tuple(task.goal() for task, _ in env.tasks)
        _GOALS[env] = goals
    return goals


def task_costs(env: Env, states: Sequence[State], planner: Planner | None = None) -> np.ndarray:
    """V*_tau(s) for every state (rows) and task (columns, ``env.tasks`` order): int64 (N, T).

    ``planner=None`` uses the env's domain default backend (``get_planner(domain=env.domain)``,
    the native planner when it is built). Raises :class:`AntplanError` naming the environment,
    task and state if any task is unsolvable (or the planner fails) from a state.
    """
    states = list(states)
    goals = task_goals(env)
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


TASK_CHUNKS = (6, 6)
"""Sizes of the first chunks of tasks (the rest form the last) in which :meth:`ExactVAP.row_until`
plans a state's task costs, the likeliest tasks first: on the restaurant's weight-5 oracle,
candidates are dropped after 6 or 12 of 41 tasks, 28 % of the searches of planning them all."""

_CHUNKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def task_chunks(env: Env) -> tuple[tuple[np.ndarray, tuple[Goal, ...]], ...]:
    """``env``'s tasks in :data:`TASK_CHUNKS`, likeliest first (ties in task order): per chunk
    the task indices and their goals (one tuple per chunk and environment, built once)."""
    chunks = _CHUNKS.get(env)
    if chunks is None or sum(len(i) for i, _ in chunks) != len(env.tasks):
        goals, order = task_goals(env), np.argsort(-task_probabilities(env), kind="stable")
        cuts = np.cumsum(TASK_CHUNKS)
        parts = [part for part in np.split(order, cuts[cuts < len(order)]) if len(part)]
        chunks = tuple((part, tuple(goals[j] for j in part)) for part in parts)
        _CHUNKS[env] = chunks
    return chunks


MEMO_STATES = 100_000
"""Most states whose exact task costs :class:`ExactVAP` keeps per environment (then it starts
over): about 20-33 MB of int64 rows."""


class ExactVAP:
    """The exact V_AP of Eq. 3 as an estimator: ``est(env, states) -> float64 (N,)``.

    Task costs come from ``planner`` (None: each env's domain default backend), one
    :func:`task_costs` batch per call for the states not met before; each state's row of task
    costs is kept per environment (the oracles score the same states again and again), and
    :func:`expected_cost` sums a row the same way in any batch, so a value never depends on
    what was asked before. :meth:`rows` gives the task costs themselves.
    """

    exact = True

    def __init__(self, planner: Planner | None = None, memo_states: int = MEMO_STATES):
        self.planner = planner
        self.memo_states = memo_states
        self._memo: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    def _env_memo(self, env: Env) -> dict:
        memo = self._memo.get(env)
        if memo is None or len(memo) > self.memo_states:
            memo = self._memo[env] = {}
        return memo

    def rows(self, env: Env, states: Sequence[State]) -> np.ndarray:
        """V*_tau(s) of every state and task: int64 (N, T), as :func:`task_costs`."""
        states = list(states)
        memo = self._env_memo(env)
        todo = list(dict.fromkeys(s for s in states if s not in memo))
        if todo:
            for s, row in zip(todo, task_costs(env, todo, self.planner), strict=True):
                memo[s] = row
        if not states:
            return np.zeros((0, len(env.tasks)), dtype=np.int64)
        return np.stack([memo[s] for s in states])

    def row_until(
        self, env: Env, state: State, lower: np.ndarray, over: Callable[[np.ndarray], bool]
    ) -> tuple[np.ndarray, bool]:
        """(row, complete): ``state``'s task costs planned chunk by chunk (:func:`task_chunks`),
        ``lower`` (a lower bound of each) where not planned yet; it stops early, incomplete,
        once ``over(row)``, where ``over`` holds of a row if it holds of every row above it
        (so of the exact one too: the caller may then drop the state). A complete row is the
        one :meth:`rows` gives, and is kept as it keeps its rows."""
        memo = self._env_memo(env)
        if state in memo:
            return memo[state], True
        planner = self.planner
        if planner is None:
            from antplan.planning import get_planner

            planner = get_planner(domain=env.domain)
        row = np.array(lower, dtype=np.int64)
        chunks = task_chunks(env)
        for k, (idx, goals) in enumerate(chunks):
            part = cost_matrix(planner, env, [state], goals)
            bad = np.flatnonzero(part[0] < 0)
            if len(bad):
                task = env.tasks[int(idx[bad[0]])][0]
                raise AntplanError(
                    f"environment {env.seed}: task '{task}' is unsolvable from a state"
                )
            row[idx] = part[0]
            if k < len(chunks) - 1 and over(row):
                return row, False
        memo[state] = row
        return row, True

    def __call__(self, env: Env, states: Sequence[State]) -> np.ndarray:
        return expected_cost(env, self.rows(env, states))
