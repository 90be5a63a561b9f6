"""Preparation: task-free hill-climbing on the (estimated) anticipatory cost (paper VI, Eq. 4).

Starting from s, each of ``iterations`` rounds samples a task tau ~ P(tau), follows tau's optimal
plan from the current state and evaluates the estimate on the env's waypoints along the way
(:meth:`~antplan.core.domain.Env.waypoints`; in the blockworld, after every ``place``, hand
empty). If the best of them has a lower estimate than the current state, the robot moves there
(executing the plan's prefix, whose cost is the preparation cost) and that state becomes the
current one.

The rounds are evaluated in blocks without changing the result: tasks are drawn up front (the
draws do not depend on the state), and while the state does not change, all remaining distinct
tasks are planned and their states scored in one estimator batch; the first round that improves
moves the robot and the rest of the block is recomputed from the new state. This is exactly the
sequential algorithm with fewer, larger estimator calls.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from antplan.anticipation.cost import draw_tasks
from antplan.core.domain import Env, State, Waypoint
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Planner


@dataclass(frozen=True)
class Preparation:
    """The prepared state, the actions and cost that reached it, and the estimate per round."""

    state: State
    actions: tuple[Action, ...]
    cost: int
    trace: np.ndarray
    """Estimate of the current state after each round (length ``iterations``), float64."""
    initial_estimate: float
    moves: int


@dataclass
class _Block:
    """The plans of a block's distinct tasks from one state and each task's best waypoint."""

    plans: dict[int, tuple[Action, ...]]
    ways: dict[int, list[Waypoint]]
    best_of: dict[int, tuple[float, int]]
    """task -> (lowest estimate along its plan, index of that waypoint); no waypoints: absent."""


def _plan_block(
    env: Env, state: State, tasks: Sequence[int], estimator, planner: Planner
) -> _Block:
    """Plan every task of ``tasks`` from ``state``; score all their waypoints in one batch."""
    ways: dict[int, list[Waypoint]] = {}
    plans: dict[int, tuple[Action, ...]] = {}
    for t in tasks:
        result = planner.solve(env, state, env.tasks[t][0].goal())
        if not result.solved:
            raise AntplanError(
                f"environment {env.seed}: task '{env.tasks[t][0]}' unsolvable while preparing"
            )
        plans[t] = tuple(tuple(a) for a in result.actions)
        ways[t] = env.waypoints(state, plans[t])
    flat = [w for t in tasks for w in ways[t]]
    est = np.asarray(estimator(env, [w.state for w in flat]), dtype=np.float64) if flat else []
    best_of: dict[int, tuple[float, int]] = {}
    k = 0
    for t in tasks:
        n = len(ways[t])
        if n:
            j = int(np.argmin(est[k : k + n]))
            best_of[t] = (float(est[k + j]), j)
        k += n
    return _Block(plans, ways, best_of)


def prepare(
    env: Env,
    state: State,
    estimator,
    iterations: int = 200,
    rng: np.random.Generator | None = None,
    *,
    planner: Planner | None = None,
) -> Preparation:
    """Hill-climb from ``state`` on ``estimator(env, states)`` for ``iterations`` rounds.

    ``planner`` defaults to the env's domain default backend; ``rng`` (default seed 0) gives
    the rounds' tasks (:func:`~antplan.anticipation.cost.draw_tasks`).
    """
    if iterations < 0:
        raise AntplanError(f"preparation iterations: expected >= 0, got {iterations}")
    if planner is None:
        from antplan.planning import get_planner

        planner = get_planner(domain=env.domain)
    rng = rng if rng is not None else np.random.default_rng(0)
    drawn = draw_tasks(env, rng, iterations)
    current = state
    current_est = float(np.asarray(estimator(env, [state]), dtype=np.float64)[0])
    initial = current_est
    actions: list[Action] = []
    cost, moves = 0, 0
    trace = np.empty(iterations, dtype=np.float64)
    i = 0
    while i < iterations:
        todo = list(dict.fromkeys(int(t) for t in drawn[i:]))
        block = _plan_block(env, current, todo, estimator, planner)
        moved = False
        while i < iterations:
            t = int(drawn[i])
            i += 1
            if t in block.best_of and block.best_of[t][0] < current_est:
                value, j = block.best_of[t]
                way = block.ways[t][j]
                actions += block.plans[t][: way.n_actions]
                cost += way.cost
                current, current_est, moves = way.state, value, moves + 1
                trace[i - 1] = current_est
                moved = True
                break
            trace[i - 1] = current_est
        if not moved:
            break
    return Preparation(current, tuple(actions), cost, trace, initial, moves)
