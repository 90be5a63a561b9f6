"""Task planners for sequences of tasks: myopic, anticipatory (paper Alg. 1) and the oracle.

All share one interface: ``planner(env, state, task) -> Decision(end_state, actions, cost,
stats)``, where ``actions`` is a plan from ``state`` that satisfies ``task``, ``cost`` its cost
and ``end_state`` the state it ends in (the start of the next task). Planners that prepare first
(section VI) also have ``prepare(env, state, rng) -> Preparation``; the others have
``prepare = None``.

* ``myopic``: the optimal plan for the task alone, V*_tau(s0) (the paper's N.L. Myopic).
* ``ap``: Alg. 1. Candidates s' from :func:`~antplan.domains.blockworld.goals.alternate_goal_states`,
  V*_{s'}(s0) for all of them in one batch (exact goal states, native ``solve_many_tasks`` when
  available), one estimator batch for ``Estimator(s')``, argmin of the sum (Eq. 2 with the learned
  V_AP); ties go to the myopic end state, whose plan is then executed as is. Otherwise only the
  chosen candidate is planned for its actions.
* ``oracle-ap``: the same with the exact V_AP (Eq. 3). Every candidate is planned for its actions
  and scored at the end state its plan actually reaches (the robot's place included), so the
  choice is exactly the argmin of V*_{s'}(s0) + V_AP(end state) over G_tau.
* ``prep-myopic``, ``prep-ap``, ``oracle-prep``: the above after task-free preparation
  (:mod:`antplan.anticipation.prepare`; oracle-prep prepares on the exact V_AP and then plans
  as oracle-ap).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Goal, Planner
from antplan.domains.blockworld.goals import (
    MAX_CANDIDATES,
    alternate_goal_states,
    manipulated_blocks,
)
from antplan.domains.blockworld.tasks import Task
from antplan.domains.blockworld.world import Env, State
from antplan.planning.simulate import simulate

Estimator = Callable[[Env, Sequence[State]], np.ndarray]
"""Anything ``est(env, states) -> float64 (N,)`` estimating V_AP (learned or exact)."""

PLANNER_NAMES = ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep")
ORACLES = ("oracle-ap", "oracle-prep")


@dataclass(frozen=True)
class Decision:
    """What a planner did for one task: the plan, its cost and the state it ends in."""

    end_state: State
    actions: tuple[Action, ...]
    cost: int
    stats: dict[str, Any] = field(default_factory=dict, compare=False)


def exact_estimator(planner: Planner | None = None) -> Estimator:
    """The exact V_AP of Eq. 3 as an estimator (native ``cost_matrix`` by default)."""
    from antplan.anticipation.cost import anticipatory_cost

    def v_ap(env: Env, states: Sequence[State]) -> np.ndarray:
        return anticipatory_cost(env, states, planner)

    v_ap.exact = True  # type: ignore[attr-defined]
    return v_ap


def _default_planner(planner: Planner | None) -> Planner:
    if planner is not None:
        return planner
    from antplan.planning import get_planner

    return get_planner()


def _solve(planner: Planner, env: Env, state: State, goal: Goal) -> tuple[int, tuple, State]:
    result = planner.solve(env, state, goal)
    if not result.solved or result.cost is None:
        raise AntplanError(
            f"environment {env.seed}: planner {getattr(planner, 'name', planner)} returned "
            f"{result.status.value} for goal {goal}"
        )
    actions = tuple(tuple(a) for a in result.actions)
    return int(result.cost), actions, simulate(env, state, actions).end


def exact_goal_costs(
    env: Env, state: State, goals: Sequence[Goal], planner: Planner | None = None
) -> np.ndarray:
    """V*_{s'}(s0) for every exact goal, int64: one native ``solve_many_tasks`` call when the
    planner is the native one, else one ``solve`` per goal."""
    planner = _default_planner(planner)
    if getattr(planner, "name", "") == "native":
        from antplan.domains.blockworld.planners.native import solve_many_tasks

        costs = np.asarray(solve_many_tasks(env, state, list(goals)), dtype=np.int64)
        if (costs < 0).any():
            raise AntplanError(f"environment {env.seed}: an alternate goal state is unsolvable")
        return costs
    return np.array([_solve(planner, env, state, g)[0] for g in goals], dtype=np.int64)


class Myopic:
    """The optimal plan for the task alone (N.L. Myopic)."""

    name = "myopic"
    prepare = None

    def __init__(self, planner: Planner | None = None):
        self.planner = _default_planner(planner)

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        cost, actions, end = _solve(self.planner, env, state, task.goal())
        return Decision(end, actions, cost, {"candidates": 1})


class Anticipatory:
    """Alg. 1: argmin over G_tau of V*_{s'}(s0) + estimate(s'); ties -> the myopic end state.

    ``exact_ends=True`` (the oracle) plans every candidate and scores it at its actual end state.
    """

    def __init__(
        self,
        estimator: Estimator,
        planner: Planner | None = None,
        *,
        name: str = "ap",
        exact_ends: bool = False,
        max_candidates: int = MAX_CANDIDATES,
    ):
        self.estimator = estimator
        self.planner = _default_planner(planner)
        self.name = name
        self.exact_ends = exact_ends
        self.max_candidates = max_candidates
        self.prepare = None

    def candidates(self, env: Env, state: State, task: Task) -> tuple[Decision, list[State]]:
        """The myopic decision and G_tau (its end state first)."""
        cost, actions, end = _solve(self.planner, env, state, task.goal())
        myopic = Decision(end, actions, cost)
        moved = manipulated_blocks(env, actions)
        cands = alternate_goal_states(env, state, task, end, moved, self.max_candidates)
        return myopic, cands

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        myopic, cands = self.candidates(env, state, task)
        if len(cands) == 1:  # G_tau = {pi's end state}: nothing to choose, no estimate needed
            return Decision(
                myopic.end_state, myopic.actions, myopic.cost, {"candidates": 1, "chosen": 0}
            )
        if self.exact_ends:
            plans = [(myopic.cost, myopic.actions, myopic.end_state)]
            plans += [_solve(self.planner, env, state, env.state_goal(c)) for c in cands[1:]]
            costs = np.array([p[0] for p in plans], dtype=np.float64)
            scored = [p[2] for p in plans]
        else:
            plans = None
            goals = [env.state_goal(c) for c in cands[1:]]
            rest = exact_goal_costs(env, state, goals, self.planner) if goals else []
            costs = np.concatenate([[myopic.cost], np.asarray(rest, dtype=np.float64)])
            scored = cands
        estimates = np.asarray(self.estimator(env, scored), dtype=np.float64).reshape(-1)
        if estimates.shape != (len(scored),):
            raise AntplanError(
                f"estimator returned {estimates.shape[0]} values for {len(scored)} states"
            )
        total = costs + estimates
        best = int(np.argmin(total))
        if not total[best] < total[0]:
            best = 0  # ties (and NaN-free equality) keep the myopic end state and plan
        stats = {
            "candidates": len(cands),
            "chosen": best,
            "estimate": float(estimates[best]),
            "myopic_estimate": float(estimates[0]),
        }
        if best == 0:
            return Decision(myopic.end_state, myopic.actions, myopic.cost, stats)
        if plans is not None:
            cost, actions, end = plans[best]
        else:
            cost, actions, end = _solve(self.planner, env, state, env.state_goal(cands[best]))
            if cost != int(costs[best]):
                raise AntplanError(
                    f"environment {env.seed}: batch cost {int(costs[best])} and planned cost "
                    f"{cost} of an alternate goal state disagree"
                )
        return Decision(end, actions, cost, stats)


class Prepared:
    """A task planner that first prepares the start state (section VI, Eq. 4)."""

    def __init__(self, name: str, inner, estimator: Estimator, iterations: int, planner=None):
        self.name = name
        self.inner = inner
        self.estimator = estimator
        self.iterations = iterations
        self.planner = _default_planner(planner)
        self.prep_key = "exact" if getattr(estimator, "exact", False) else "learned"

    def prepare(self, env: Env, state: State, rng: np.random.Generator):
        from antplan.anticipation.prepare import prepare

        return prepare(env, state, self.estimator, self.iterations, rng, planner=self.planner)

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        return self.inner(env, state, task)


def make_planner(
    name: str,
    estimator: Estimator | None = None,
    planner: Planner | None = None,
    *,
    prep_iterations: int = 200,
    max_candidates: int = MAX_CANDIDATES,
):
    """The sequence planner called ``name`` (one of :data:`PLANNER_NAMES`)."""
    planner = _default_planner(planner)
    if name not in PLANNER_NAMES:
        raise AntplanError(f"unknown planner '{name}' (known: {', '.join(PLANNER_NAMES)})")
    if name == "myopic":
        return Myopic(planner)
    if name.startswith("oracle"):
        est = exact_estimator(None if getattr(planner, "name", "") == "native" else planner)
        ap = Anticipatory(
            est, planner, name="oracle-ap", exact_ends=True, max_candidates=max_candidates
        )
        if name == "oracle-ap":
            return ap
        return Prepared(name, ap, est, prep_iterations, planner)
    if estimator is None:
        raise AntplanError(f"planner '{name}' needs an estimator (--model)")
    if name == "ap":
        return Anticipatory(estimator, planner, max_candidates=max_candidates)
    inner = (
        Myopic(planner)
        if name == "prep-myopic"
        else Anticipatory(estimator, planner, name="ap", max_candidates=max_candidates)
    )
    return Prepared(name, inner, estimator, prep_iterations, planner)
