"""Preparation: task-free hill-climbing on the (estimated) anticipatory cost (paper VI, Eq. 4).

Starting from s, each of ``iterations`` rounds samples a task tau ~ P(tau), follows tau's optimal
plan from the current state and evaluates the estimate on the states along the way (after every
``place``, hand empty). If the best of them has a lower estimate than the current state, the
robot moves there (executing the plan's prefix, whose cost is the preparation cost) and that
state becomes the current one.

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

from antplan.anticipation.cost import task_probabilities
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Planner
from antplan.domains.blockworld.world import Env, State
from antplan.planning.simulate import simulate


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


def _waypoints(env: Env, state: State, actions: Sequence[Action]) -> list[tuple[State, int, int]]:
    """(state after a place, cost so far, number of actions so far) along a plan."""
    trace = simulate(env, state, actions)
    out, cost = [], 0
    for i, action in enumerate(actions):
        _, c = env.apply(trace.states[i], tuple(action))
        cost += c
        if action[0].lower() == "place":
            out.append((trace.states[i + 1], cost, i + 1))
    return out


def prepare(
    env: Env,
    state: State,
    estimator,
    iterations: int = 200,
    rng: np.random.Generator | None = None,
    *,
    planner: Planner | None = None,
) -> Preparation:
    """Hill-climb from ``state`` on ``estimator(env, states)`` for ``iterations`` rounds."""
    if iterations < 0:
        raise AntplanError(f"preparation iterations: expected >= 0, got {iterations}")
    if planner is None:
        from antplan.planning import get_planner

        planner = get_planner()
    rng = rng if rng is not None else np.random.default_rng(0)
    probs = task_probabilities(env)
    drawn = rng.choice(len(env.tasks), size=iterations, p=probs) if iterations else []
    current = state
    current_est = float(np.asarray(estimator(env, [state]), dtype=np.float64)[0])
    initial = current_est
    actions: list[Action] = []
    cost, moves = 0, 0
    trace = np.empty(iterations, dtype=np.float64)
    i = 0
    while i < iterations:
        # Plan every distinct remaining task from the current state; score all waypoints at once.
        todo = list(dict.fromkeys(int(t) for t in drawn[i:]))
        ways: dict[int, list[tuple[State, int, int]]] = {}
        plans: dict[int, tuple] = {}
        for t in todo:
            result = planner.solve(env, current, env.tasks[t][0].goal())
            if not result.solved:
                raise AntplanError(
                    f"environment {env.seed}: task '{env.tasks[t][0]}' unsolvable while preparing"
                )
            plans[t] = tuple(tuple(a) for a in result.actions)
            ways[t] = _waypoints(env, current, plans[t])
        flat = [w for t in todo for w in ways[t]]
        est = np.asarray(estimator(env, [w[0] for w in flat]), dtype=np.float64) if flat else []
        best_of: dict[int, tuple[float, int]] = {}
        k = 0
        for t in todo:
            n = len(ways[t])
            if n:
                j = int(np.argmin(est[k : k + n]))
                best_of[t] = (float(est[k + j]), j)
            k += n
        moved = False
        while i < iterations:
            t = int(drawn[i])
            i += 1
            if t in best_of and best_of[t][0] < current_est:
                value, j = best_of[t]
                new_state, prefix_cost, n_actions = ways[t][j]
                actions += plans[t][:n_actions]
                cost += prefix_cost
                current, current_est, moves = new_state, value, moves + 1
                trace[i - 1] = current_est
                moved = True
                break
            trace[i - 1] = current_est
        if not moved:
            break
    return Preparation(current, tuple(actions), cost, trace, initial, moves)
