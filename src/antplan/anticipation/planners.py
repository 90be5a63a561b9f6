"""Sequence policies for sequences of tasks: myopic, anticipatory (paper Alg. 1) and the oracle.

All share one interface: ``policy(env, state, task) -> Decision(end_state, actions, cost,
stats)``, where ``actions`` is a plan from ``state`` that satisfies ``task``, ``cost`` its cost
and ``end_state`` the state it ends in (the start of the next task). Policies that prepare first
(section VI) also have ``prepare(env, state, rng) -> Preparation``; the others have
``prepare = None``. Each policy plans with a *backend* (any
:class:`~antplan.core.types.Planner`; by default the env's domain default backend), asked
for capabilities, never by name.

* ``myopic``: the optimal plan for the task alone, V*_tau(s0) (the paper's N.L. Myopic).
* ``ap``: Alg. 1. Candidates s' from the env's
  :meth:`~antplan.core.domain.Env.alternate_goal_states`, V*_{s'}(s0) for all of them in one
  batch (exact goal states, :func:`~antplan.planning.base.solve_many`), one estimator batch
  for ``ValueEstimator(s')``, argmin of the sum (Eq. 2 with the learned V_AP); ties go to the
  myopic end state, whose plan is then executed as is. Otherwise only the chosen candidate is
  planned for its actions.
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
from functools import cache
from typing import Any

import numpy as np

from antplan.core.domain import Env, State, Task
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Goal, Planner
from antplan.planning.base import solve_checked, solve_many
from antplan.planning.simulate import simulate

ValueEstimator = Callable[[Env, Sequence[State]], np.ndarray]
"""Anything ``est(env, states) -> float64 (N,)`` estimating V_AP (learned or exact)."""

MAX_CANDIDATES = 5000
"""Most alternate goal states kept per decision (the ``limit`` of
:meth:`~antplan.core.domain.Env.alternate_goal_states`)."""

POLICY_NAMES = ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep")
"""Every sequence policy :func:`make_planner` builds, in report order."""
ORACLES = ("oracle-ap", "oracle-prep")
"""The policies that use the exact V_AP (no model, many more planner calls)."""
LEARNED = ("ap", "prep-myopic", "prep-ap")
"""The policies that need a learned estimator (a model)."""


@dataclass(frozen=True)
class Decision:
    """What a policy did for one task: the plan, its cost and the state it ends in."""

    end_state: State
    actions: tuple[Action, ...]
    cost: int
    stats: dict[str, Any] = field(default_factory=dict, compare=False)


def exact_estimator(planner: Planner | None = None) -> ValueEstimator:
    """The exact V_AP of Eq. 3 as an estimator, computed with ``planner`` (default: the env's
    domain default backend); a cost-matrix capable planner answers each batch in one call."""
    from antplan.anticipation.cost import anticipatory_cost

    def v_ap(env: Env, states: Sequence[State]) -> np.ndarray:
        return anticipatory_cost(env, states, planner)

    v_ap.exact = True  # type: ignore[attr-defined]
    return v_ap


@cache
def _domain_backend(domain: str) -> Planner:
    from antplan.planning import get_planner

    return get_planner(domain=domain)


def _backend(planner: Planner | None, env: Env) -> Planner:
    """``planner``, or the default backend of ``env``'s domain (built once per domain)."""
    return planner if planner is not None else _domain_backend(env.domain)


def _solve(planner: Planner, env: Env, state: State, goal: Goal) -> tuple[int, tuple, State]:
    """(cost, actions, end state) of an optimal plan; raises unless it is solved."""
    result = solve_checked(planner, env, state, goal)
    actions = tuple(tuple(a) for a in result.actions)
    return int(result.cost), actions, simulate(env, state, actions).end


def exact_goal_costs(
    env: Env, state: State, goals: Sequence[Goal], planner: Planner | None = None
) -> np.ndarray:
    """V*_{s'}(s0) for every exact goal: int64 (len(goals),). One batch call when the planner
    can solve many goals at once, else one ``solve`` per goal."""
    costs = solve_many(_backend(planner, env), env, state, goals)
    if (costs < 0).any():
        raise AntplanError(f"environment {env.seed}: an alternate goal state is unsolvable")
    return costs


class Myopic:
    """The optimal plan for the task alone (N.L. Myopic)."""

    name = "myopic"
    prepare = None

    def __init__(self, planner: Planner | None = None):
        self.planner = planner

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        cost, actions, end = _solve(_backend(self.planner, env), env, state, task.goal())
        return Decision(end, actions, cost, {"candidates": 1})


class Anticipatory:
    """Alg. 1: argmin over G_tau of V*_{s'}(s0) + estimate(s'); ties -> the myopic end state.

    ``exact_ends=True`` (the oracle) plans every candidate and scores it at its actual end state.
    """

    def __init__(
        self,
        estimator: ValueEstimator,
        planner: Planner | None = None,
        *,
        name: str = "ap",
        exact_ends: bool = False,
        max_candidates: int = MAX_CANDIDATES,
    ):
        self.estimator = estimator
        self.planner = planner
        self.name = name
        self.exact_ends = exact_ends
        self.max_candidates = max_candidates
        self.prepare = None

    def candidates(self, env: Env, state: State, task: Task) -> tuple[Decision, list[State]]:
        """The myopic decision and G_tau (its end state first)."""
        cost, actions, end = _solve(_backend(self.planner, env), env, state, task.goal())
        myopic = Decision(end, actions, cost)
        cands = env.alternate_goal_states(state, task, actions, end, self.max_candidates)
        return myopic, cands

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        myopic, cands = self.candidates(env, state, task)
        if len(cands) == 1:  # G_tau = {pi's end state}: nothing to choose, no estimate needed
            return Decision(
                myopic.end_state, myopic.actions, myopic.cost, {"candidates": 1, "chosen": 0}
            )
        planner = _backend(self.planner, env)
        if self.exact_ends:
            plans = [(myopic.cost, myopic.actions, myopic.end_state)]
            plans += [_solve(planner, env, state, env.state_goal(c)) for c in cands[1:]]
            costs = np.array([p[0] for p in plans], dtype=np.float64)
            scored = [p[2] for p in plans]
        else:
            plans = None
            goals = [env.state_goal(c) for c in cands[1:]]
            rest = exact_goal_costs(env, state, goals, planner)
            costs = np.concatenate([[myopic.cost], np.asarray(rest, dtype=np.float64)])
            scored = cands
        best, stats = self._choose(env, scored, costs)
        stats = {"candidates": len(cands), **stats}
        if best == 0:
            return Decision(myopic.end_state, myopic.actions, myopic.cost, stats)
        if plans is not None:
            cost, actions, end = plans[best]
        else:
            cost, actions, end = _solve(planner, env, state, env.state_goal(cands[best]))
            if cost != int(costs[best]):
                raise AntplanError(
                    f"environment {env.seed}: batch cost {int(costs[best])} and planned cost "
                    f"{cost} of an alternate goal state disagree"
                )
        return Decision(end, actions, cost, stats)

    def _choose(
        self, env: Env, scored: Sequence[State], costs: np.ndarray
    ) -> tuple[int, dict[str, Any]]:
        """Index of argmin(costs + estimates) (0 unless strictly better) and its stats."""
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
            "chosen": best,
            "estimate": float(estimates[best]),
            "myopic_estimate": float(estimates[0]),
        }
        return best, stats


class Prepared:
    """A policy that first prepares the start state (section VI, Eq. 4), then runs ``inner``."""

    def __init__(
        self,
        name: str,
        inner: Myopic | Anticipatory,
        estimator: ValueEstimator,
        iterations: int,
        planner: Planner | None = None,
    ):
        self.name = name
        self.inner = inner
        self.estimator = estimator
        self.iterations = iterations
        self.planner = planner
        self.prep_key = "exact" if getattr(estimator, "exact", False) else "learned"

    def prepare(self, env: Env, state: State, rng: np.random.Generator):
        from antplan.anticipation.prepare import prepare

        return prepare(env, state, self.estimator, self.iterations, rng, planner=self.planner)

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        return self.inner(env, state, task)


def make_planner(
    name: str,
    estimator: ValueEstimator | None = None,
    planner: Planner | None = None,
    *,
    prep_iterations: int = 200,
    max_candidates: int = MAX_CANDIDATES,
):
    """The sequence policy called ``name`` (one of :data:`POLICY_NAMES`) on backend ``planner``
    (default: each env's domain default backend); :data:`LEARNED` ones need ``estimator``."""
    if name not in POLICY_NAMES:
        raise AntplanError(f"unknown planner '{name}' (known: {', '.join(POLICY_NAMES)})")
    if name == "myopic":
        return Myopic(planner)
    if name in ORACLES:
        est = exact_estimator(planner)
        ap = Anticipatory(
            est, planner, name="oracle-ap", exact_ends=True, max_candidates=max_candidates
        )
        if name == "oracle-ap":
            return ap
        return Prepared(name, ap, est, prep_iterations, planner)
    if estimator is None:
        raise AntplanError(f"planner '{name}' needs a learned estimator (a model)")
    if name == "ap":
        return Anticipatory(estimator, planner, max_candidates=max_candidates)
    inner = (
        Myopic(planner)
        if name == "prep-myopic"
        else Anticipatory(estimator, planner, name="ap", max_candidates=max_candidates)
    )
    return Prepared(name, inner, estimator, prep_iterations, planner)
