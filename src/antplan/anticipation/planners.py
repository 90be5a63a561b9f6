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
* ``oracle-ap``: the same with the exact V_AP (Eq. 3). Every candidate is planned and scored at
  the end state its plan actually reaches (the robot's place included), so the choice is exactly
  the argmin of V*_{s'}(s0) + V_AP(end state) over G_tau. A planner with ``plan_ends`` gives
  every candidate's (cost, end) in one batch (only the chosen one is planned for its actions),
  and one with ``lower_bounds`` lets the exact V_AP be computed only where it can decide the
  argmin (branch and bound: the same choice, ties included).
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

from antplan.core.candidates import ALG1, parse_generator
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
EXTRA_POLICIES = ("oracle-h",)
"""Policies beyond the paper's six (never run by default): ``oracle-h`` is oracle-ap scoring
with the expected myopic cost of the next H tasks (issue 15's horizon option)."""
ALL_POLICIES = POLICY_NAMES + EXTRA_POLICIES
"""Every policy :func:`make_planner` builds."""
ORACLES = ("oracle-ap", "oracle-prep", "oracle-h")
"""The policies that use exact planning values (no model, many more planner calls)."""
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
    v_ap.vap_backend = (planner,)  # type: ignore[attr-defined]  # this very V_AP: may prune
    return v_ap


@cache
def _domain_backend(domain: str) -> Planner:
    from antplan.planning import get_planner

    return get_planner(domain=domain)


def _backend(planner: Planner | None, env: Env) -> Planner:
    """``planner``, or the default backend of ``env``'s domain (built once per domain)."""
    return planner if planner is not None else _domain_backend(env.domain)


def _solve(
    planner: Planner, env: Env, state: State, goal: Goal, checked: bool = True
) -> tuple[int, tuple, State]:
    """(cost, actions, end state) of an optimal plan; raises unless it is solved.

    ``checked=False`` takes the end state from the env's unchecked ``plan_end`` when it has
    one (the oracle's candidate plans: only the chosen one is executed, and every executed
    plan is replayed in the simulator by the evaluation)."""
    result = solve_checked(planner, env, state, goal)
    actions = tuple(tuple(a) for a in result.actions)
    fast = None if checked else getattr(env, "plan_end", None)
    end = fast(state, actions) if fast is not None else simulate(env, state, actions).end
    return int(result.cost), actions, end


def exact_goal_costs(
    env: Env, state: State, goals: Sequence[Goal], planner: Planner | None = None
) -> np.ndarray:
    """V*_{s'}(s0) for every exact goal: int64 (len(goals),). One batch call when the planner
    can solve many goals at once, else one ``solve`` per goal."""
    costs = solve_many(_backend(planner, env), env, state, goals)
    if (costs < 0).any():
        raise AntplanError(f"environment {env.seed}: an alternate goal state is unsolvable")
    return costs


def _candidate_plans(
    planner: Planner, env: Env, state: State, cands: Sequence[State]
) -> list[tuple[int, tuple | None, State]]:
    """(cost, actions, end state) of the plan to every candidate as an exact goal; ``actions``
    None when the planner gave only (cost, end) in one batch (its ``plan_ends``, the plan its
    ``solve`` finds: tests/anticipation/test_oracle_speedups.py)."""
    batch = getattr(planner, "plan_ends", None)
    if batch is None:
        return [_solve(planner, env, state, env.state_goal(c), False) for c in cands]
    out = []
    for cost, end in batch(env, state, cands):
        if cost < 0:
            raise AntplanError(f"environment {env.seed}: an alternate goal state is unsolvable")
        out.append((int(cost), None, end))
    return out


def _candidate_costs(planner: Planner, env: Env, state: State, cands: Sequence[State]):
    """V*_{s'}(s0) of every candidate as an exact goal (:func:`exact_goal_costs`), from the
    planner's ``plan_ends`` batch when it has one (the same optimal costs)."""
    batch = getattr(planner, "plan_ends", None)
    if batch is None:
        return exact_goal_costs(env, state, [env.state_goal(c) for c in cands], planner)
    return np.array([p[0] for p in _candidate_plans(planner, env, state, cands)], dtype=np.int64)


def _replan(planner: Planner, env: Env, state: State, cand: State, batch: tuple) -> tuple:
    """The chosen candidate's plan with its actions; raises unless it matches the batch's."""
    plan = _solve(planner, env, state, env.state_goal(cand), False)
    if plan[0] != batch[0] or plan[2] != batch[2]:
        raise AntplanError(
            f"environment {env.seed}: batch plan (cost {batch[0]}) and planned cost {plan[0]} "
            "of an alternate goal state disagree"
        )
    return plan


def _bounded_exact(
    estimator: ValueEstimator, env: Env, states: Sequence[State], costs: np.ndarray
) -> np.ndarray | None:
    """The exact V_AP where it decides the argmin of ``costs`` + V_AP, by branch and bound.

    Exact (bit for bit the values ``estimator`` gives) for state 0 and for every state whose
    ``costs`` + lower bound (the planner's admissible ``lower_bounds`` of each task cost,
    weighted by P(tau)) does not exceed the best exact total; elsewhere the bound, whose total
    is then above the minimum, so the argmin and its ties are unchanged. None (compute them
    all) unless ``estimator`` is :func:`exact_estimator`'s and its planner has
    ``lower_bounds``."""
    marked = getattr(estimator, "vap_backend", None)
    if marked is None or len(states) < 3:
        return None
    planner = _backend(marked[0], env)
    bounds = getattr(planner, "lower_bounds", None)
    if bounds is None:
        return None
    from antplan.anticipation.cost import expected_cost

    matrix = np.asarray(bounds(env, states, [t.goal() for t, _ in env.tasks]), dtype=np.int64)
    key = costs + expected_cost(env, matrix)
    best, todo = np.inf, [0]
    for i in np.argsort(key, kind="stable").tolist():
        if i == 0:
            continue
        if todo and (len(todo) >= _BATCH or key[i] > best + _slack(best)):
            best = min(best, _exact_rows(env, states, costs, matrix, todo, planner))
            todo = []
        if key[i] > best + _slack(best):
            break  # sorted: every later state's total is above the best too
        todo.append(i)
    if todo:
        _exact_rows(env, states, costs, matrix, todo, planner)
    return expected_cost(env, matrix)  # the shape of the unpruned call: the same bits per row


_BATCH = 8
"""States per exact V_AP batch of :func:`_bounded_exact`."""


def _slack(best: float) -> float:
    """Float margin of the bound test (integer costs, P(tau) summing to 1)."""
    return 1e-9 * (1.0 + abs(best))


def _exact_rows(env: Env, states, costs, matrix: np.ndarray, rows: list, planner) -> float:
    """Exact task costs of ``rows`` into ``matrix``; the least total among them."""
    from antplan.anticipation.cost import expected_cost, task_costs

    exact = task_costs(env, [states[i] for i in rows], planner)
    matrix[rows] = exact
    return float(np.min(costs[rows] + expected_cost(env, exact)))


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
        generator: str = ALG1,
    ):
        self.estimator = estimator
        self.planner = planner
        self.name = name
        self.exact_ends = exact_ends
        self.max_candidates = max_candidates
        self.generator = generator
        self.prepare = None

    def candidates(self, env: Env, state: State, task: Task) -> tuple[Decision, list[State]]:
        """The myopic decision and G_tau (its end state first)."""
        cost, actions, end = _solve(_backend(self.planner, env), env, state, task.goal())
        myopic = Decision(end, actions, cost)
        limit = self.max_candidates
        if self.generator == ALG1:  # the protocol's original call: every domain has it
            cands = env.alternate_goal_states(state, task, actions, end, limit)
        else:
            cands = env.alternate_goal_states(
                state, task, actions, end, limit, generator=self.generator
            )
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
            plans += _candidate_plans(planner, env, state, cands[1:])
            costs = np.array([p[0] for p in plans], dtype=np.float64)
            scored = [p[2] for p in plans]
        else:
            plans = None
            rest = _candidate_costs(planner, env, state, cands[1:])
            costs = np.concatenate([[myopic.cost], np.asarray(rest, dtype=np.float64)])
            scored = cands
        best, stats = self._choose(env, scored, costs)
        stats = {"candidates": len(cands), **stats}
        if best == 0:
            return Decision(myopic.end_state, myopic.actions, myopic.cost, stats)
        if plans is not None:
            cost, actions, end = plans[best]
            if actions is None:  # planned for (cost, end) only: now for its actions
                cost, actions, end = _replan(planner, env, state, cands[best], plans[best])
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
        estimates = _bounded_exact(self.estimator, env, scored, costs)
        if estimates is None:
            estimates = self.estimator(env, scored)
        estimates = np.asarray(estimates, dtype=np.float64).reshape(-1)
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


def candidate_generator(domain: str, text: str) -> str:
    """The canonical spelling of candidate generator ``text`` in ``domain`` (one-line
    :class:`AntplanError` unless the domain offers it; a domain that declares no
    ``candidate_generators`` offers ``alg1`` only)."""
    from antplan.domains import get_domain

    known = getattr(get_domain(domain), "candidate_generators", None) or {ALG1: (0, "Alg. 1")}
    return str(parse_generator(text, known))


def make_planner(
    name: str,
    estimator: ValueEstimator | None = None,
    planner: Planner | None = None,
    *,
    prep_iterations: int = 200,
    max_candidates: int = MAX_CANDIDATES,
    generator: str = ALG1,
    horizon: int = 1,
    horizon_samples: int = 64,
):
    """The sequence policy called ``name`` (one of :data:`POLICY_NAMES` or
    :data:`EXTRA_POLICIES`) on backend ``planner`` (default: each env's domain default
    backend); :data:`LEARNED` ones need ``estimator``. ``generator`` widens every A.P. policy's
    candidates (``alg1``: Alg. 1); ``oracle-h`` scores them with the myopic ``horizon``-task
    cost (:mod:`antplan.anticipation.horizon`, ``horizon_samples`` rollouts)."""
    if name not in ALL_POLICIES:
        raise AntplanError(f"unknown planner '{name}' (known: {', '.join(ALL_POLICIES)})")
    if name == "myopic":
        return Myopic(planner)
    opts = {"max_candidates": max_candidates, "generator": generator}
    if name == "oracle-h":
        from antplan.anticipation.horizon import horizon_estimator

        est = horizon_estimator(horizon, horizon_samples, planner)
        return Anticipatory(est, planner, name="oracle-h", exact_ends=True, **opts)
    if name in ORACLES:
        est = exact_estimator(planner)
        ap = Anticipatory(est, planner, name="oracle-ap", exact_ends=True, **opts)
        if name == "oracle-ap":
            return ap
        return Prepared(name, ap, est, prep_iterations, planner)
    if estimator is None:
        raise AntplanError(f"planner '{name}' needs a learned estimator (a model)")
    if name == "ap":
        return Anticipatory(estimator, planner, **opts)
    inner = (
        Myopic(planner)
        if name == "prep-myopic"
        else Anticipatory(estimator, planner, name="ap", **opts)
    )
    return Prepared(name, inner, estimator, prep_iterations, planner)
