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
  planned for its actions. Every state is estimated as the next task starts from it,
  ``env.settle(s')`` (the identity in the blockworld).
* ``oracle-ap``: the same with the exact V_AP (Eq. 3). Every candidate is scored at
  the end state its plan actually reaches (the robot's place included), so the choice is exactly
  the argmin of V*_{s'}(s0) + V_AP(end state) over G_tau. A planner with ``plan_ends`` gives
  every candidate's (cost, end) in one batch (only the chosen one is planned for its actions),
  and one with ``lower_bounds`` lets the exact V_AP be computed only where it can decide the
  argmin (branch and bound: the same choice, ties included). With ``target_bounds`` and
  ``end_bounds`` too (the restaurant), candidates are planned only where they can decide it
  (:func:`_pruned_oracle`).
* ``prep-myopic``, ``prep-ap``, ``oracle-prep``: the above after task-free preparation
  (:mod:`antplan.anticipation.prepare`; oracle-prep prepares on the exact V_AP and then plans
  as oracle-ap).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

import numpy as np

from antplan.anticipation.cost import ExactVAP, expected_cost, row_value, task_goals
from antplan.core.candidates import ALG1, parse_generator
from antplan.core.domain import Env, State, Task
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Goal, Planner
from antplan.planning.base import has, solve_checked, solve_many
from antplan.planning.simulate import simulate

ValueEstimator = Callable[[Env, Sequence[State]], np.ndarray]
"""Anything ``est(env, states) -> float64 (N,)`` estimating V_AP (learned or exact)."""

PRUNE_FROM = 16
"""Fewest candidates for which A.P. and the oracle branch and bound over the candidates' plans
(planner bounds, one plan at a time); below it planning them all in one batch is faster (the
blockworld's 3-5 candidates), and either way the choice is the same."""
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
ACCEPT_RULES = ("all", "below-myopic")
"""Which candidates A.P. may choose: ``all`` (Alg. 1, Eq. 2) or ``below-myopic``, only those
whose V is below the myopic end state's (the restaurant follow-up's rule), then the least
cost + w V among them and the myopic end state."""
ORACLES = ("oracle-ap", "oracle-prep", "oracle-h")
"""The policies that use exact planning values (no model, many more planner calls)."""
LEARNED = ("ap", "prep-myopic", "prep-ap")
"""The policies that need a learned estimator (a model)."""


ORACLE_PREP_ROUNDS = 200
"""``oracle-prep``'s hill-climbing rounds (the paper's) when the learned policies anneal. Chosen
when annealing on the exact V_AP walked into cluttered states (ten objects on one container)
whose ``clear`` task exceeded the exact planner's former node limit; the restaurant's planner
now solves those (docs/restaurant.md), and the rounds stay so that recorded oracle-prep
results keep their meaning (docs/results-restaurant.md)."""


@dataclass(frozen=True)
class Decision:
    """What a policy did for one task: the plan, its cost and the state it ends in."""

    end_state: State
    actions: tuple[Action, ...]
    cost: int
    stats: dict[str, Any] = field(default_factory=dict, compare=False)


def exact_estimator(planner: Planner | None = None) -> ValueEstimator:
    """The exact V_AP of Eq. 3 as an estimator, computed with ``planner`` (default: the env's
    domain default backend): an :class:`~antplan.anticipation.cost.ExactVAP`."""
    return ExactVAP(planner)


@lru_cache(maxsize=4096)
def goal_of(task: Task) -> Goal:
    """``task.goal()``, built once per task (tasks are immutable; policies ask at every
    decision)."""
    return task.goal()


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
    ``solve`` finds: tests/anticipation/test_oracle_speedups.py). A planner that reaches a
    resource limit raises (an error, as every other planner failure)."""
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
    return np.array([p[0] for p in _candidate_plans(planner, env, state, cands)], dtype=float)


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
    if not isinstance(estimator, ExactVAP) or len(states) < 3:
        return None
    planner = _backend(estimator.planner, env)
    bounds = getattr(planner, "lower_bounds", None)
    if bounds is None:
        return None
    matrix = np.asarray(bounds(env, states, task_goals(env)), dtype=np.int64)
    key = costs + expected_cost(env, matrix)
    best, todo = np.inf, [0]
    for i in np.argsort(key, kind="stable").tolist():
        if i == 0:
            continue
        if todo and (len(todo) >= _BATCH or key[i] > best + _slack(best)):
            best = min(best, _exact_rows(env, states, costs, matrix, todo, estimator))
            todo = []
        if key[i] > best + _slack(best):
            break  # sorted: every later state's total is above the best too
        todo.append(i)
    if todo:
        _exact_rows(env, states, costs, matrix, todo, estimator)
    return expected_cost(env, matrix)  # the shape of the unpruned call: the same bits per row


_BATCH = 8
"""States per exact V_AP batch of :func:`_bounded_exact`."""


def _slack(best: float) -> float:
    """Float margin of the bound test (integer costs, P(tau) summing to 1)."""
    return 1e-9 * (1.0 + abs(best))


def _exact_rows(
    env: Env, states, costs, matrix: np.ndarray, rows: list, estimator: ExactVAP
) -> float:
    """Exact task costs of ``rows`` into ``matrix``; the least total among them."""
    exact = estimator.rows(env, [states[i] for i in rows])
    matrix[rows] = exact
    return float(np.min(costs[rows] + expected_cost(env, exact)))


def _bounds(planner: Planner) -> bool:
    """Whether ``planner`` can take part in a branch and bound: admissible ``target_bounds``
    and ``plan_ends`` (:func:`_branch_and_bound`)."""
    return (
        getattr(planner, "target_bounds", None) is not None
        and getattr(planner, "plan_ends", None) is not None
    )


def _prunes(planner: Planner, estimator: ValueEstimator) -> bool:
    """Whether the learned A.P. plans only the candidates that can decide its choice
    (:func:`_pruned_costs`: a planner with bounds, an estimator that does not plan itself)."""
    return _bounds(planner) and not isinstance(estimator, ExactVAP)


def _pruned_costs(
    planner: Planner, env: Env, state: State, cands: Sequence[State], myopic_cost: int, wv
) -> np.ndarray:
    """Plan costs of the candidates (``[0]``: the myopic plan's) where they can decide
    argmin(cost + ``wv``), by branch and bound: candidates in the order of their admissible
    ``target_bounds`` + ``wv``, planned until that key exceeds the best exact total; the others
    keep their bound, whose total is then above the minimum, so the argmin and its ties are
    those of planning every candidate. float64 (len(cands),)."""
    costs = np.concatenate(
        [[float(myopic_cost)], np.asarray(planner.target_bounds(env, state, cands[1:]), float)]
    )
    _branch_and_bound(planner, env, state, cands, costs, costs + wv,
                      lambda i, cost, end, best: float(cost + wv[i]))  # fmt: skip
    return costs


def _branch_and_bound(planner: Planner, env: Env, state: State, cands, costs, key, total) -> None:
    """Plan the candidates in the order of their admissible ``key`` (``key[0]``: the myopic
    plan's exact total) while the key is within the best total so far. ``total(i, cost, end,
    best)`` takes a planned one and gives its exact total, or None where it is bounded above
    ``best``; ``costs[i]`` becomes its plan's cost."""
    best = float(key[0])
    for i in (np.argsort(key[1:], kind="stable") + 1).tolist():
        if key[i] > best + _slack(best):
            break  # sorted: every later candidate's total is above the best too
        ((cost, end),) = planner.plan_ends(env, state, [cands[i]])
        if cost < 0:
            raise AntplanError(f"environment {env.seed}: an alternate goal state is unsolvable")
        costs[i] = cost
        exact = total(i, int(cost), end, best)
        best = best if exact is None else min(best, exact)


def _pruned_oracle(
    planner: Planner, estimator: ValueEstimator, env: Env, state: State, first: tuple,
    cands: Sequence[State], weight: float, prune_from: int = 3, accept: str = "all",
) -> tuple[list, np.ndarray, np.ndarray] | None:  # fmt: skip
    """The oracle's argmin of cost + ``weight`` x exact V_AP(settled end state) by branch and
    bound: (plans, costs, estimates) whose :meth:`Anticipatory._pick` is that of planning and
    scoring every candidate, ties included.

    Candidates are taken in the order of an admissible key, the planner's ``target_bounds`` of
    the plan cost + ``weight`` x the V_AP of the V_AP planner's ``end_bounds`` (any end state a
    plan to the candidate can reach); each is planned while its key is within the best exact
    total, then bounded again at its actual end (``lower_bounds``) before its exact V_AP. The
    others keep their keys (totals above the minimum) and ``plans[i]`` None; under
    ``accept="below-myopic"`` a candidate whose exact V is not below the myopic end state's
    neither wins nor bounds. None (plan them all) without those methods."""
    if not isinstance(estimator, ExactVAP) or len(cands) < prune_from or not _bounds(planner):
        return None
    vplanner = _backend(estimator.planner, env)
    if getattr(vplanner, "end_bounds", None) is None:
        return None
    goals = task_goals(env)
    costs = np.concatenate([[float(first[0])], planner.target_bounds(env, state, cands[1:])])
    exact0 = estimator.rows(env, [env.settle(first[2])])
    matrix = np.concatenate([exact0, vplanner.end_bounds(env, cands[1:], goals)]).astype(np.int64)
    key = costs + weight * expected_cost(env, matrix)
    v0 = expected_cost(env, exact0)[0]
    plans: list = [first] + [None] * (len(cands) - 1)

    def total(i: int, cost: int, end: State, best: float) -> float | None:
        plans[i], settled = (cost, None, end), env.settle(end)
        matrix[i] = vplanner.lower_bounds(env, [settled], goals)[0]
        limit = best + _slack(best)

        def over(row: np.ndarray) -> bool:
            return cost + weight * row_value(env, row) > limit

        if over(matrix[i]):
            return None  # bounded at its actual end: no exact V_AP needed
        matrix[i], complete = estimator.row_until(env, settled, matrix[i], over)
        if not complete:
            return None  # bounded by the tasks planned so far (lower bounds for the rest)
        value = expected_cost(env, matrix[i : i + 1])[0]
        if accept == "below-myopic" and not value < v0:
            return None  # not acceptable: it can never be chosen, nor bound the others
        return float(cost + weight * value)

    _branch_and_bound(planner, env, state, cands, costs, key, total)
    return plans, costs, expected_cost(env, matrix)


class Myopic:
    """The optimal plan for the task alone (N.L. Myopic)."""

    name = "myopic"
    prepare = None

    def __init__(self, planner: Planner | None = None):
        self.planner = planner

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        cost, actions, end = _solve(_backend(self.planner, env), env, state, goal_of(task))
        return Decision(end, actions, cost, {"candidates": 1})


class Anticipatory:
    """Alg. 1: argmin over G_tau of V*_{s'}(s0) + estimate(s'); ties -> the myopic end state.

    ``exact_ends=True`` (the oracle) scores every candidate at the end state its plan reaches.
    ``weight`` w scores V*_{s'}(s0) + w estimate(s') (the paper: 1; the restaurant follow-up
    ranks by cost + 5 V). From ``prune_from`` candidates on, the candidates' plans are branched
    and bounded where the planner gives bounds (:data:`PRUNE_FROM`; the same choice).
    ``accept="below-myopic"`` lets it choose only candidates whose V is below the myopic end
    state's (:data:`ACCEPT_RULES`).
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
        weight: float = 1.0,
        prune_from: int = PRUNE_FROM,
        accept: str = "all",
    ):
        if not (isinstance(weight, int | float) and 0 < weight < float("inf")):
            raise AntplanError(f"A.P. weight: expected a positive number, got {weight!r}")
        if accept not in ACCEPT_RULES:
            known = ", ".join(ACCEPT_RULES)
            raise AntplanError(f"A.P. acceptance rule '{accept}': expected one of {known}")
        self.estimator = estimator
        self.planner = planner
        self.name = name
        self.exact_ends = exact_ends
        self.max_candidates = max_candidates
        self.generator = generator
        self.weight = float(weight)
        self.prune_from = prune_from
        self.accept = accept
        self.prepare = None

    def candidates(self, env: Env, state: State, task: Task) -> tuple[Decision, list[State]]:
        """The myopic decision and G_tau (its end state first); in one call where the planner
        can ``decide`` (Alg. 1's candidates of the plan ``solve`` finds: the same list)."""
        planner, limit = _backend(self.planner, env), self.max_candidates
        if self.generator == ALG1 and has(planner, Capability.DECIDE):
            d = planner.decide(env, state, task, goal_of(task), limit, limit)
            if d.cost < 0:
                raise AntplanError(f"environment {env.seed}: task '{task}' is unsolvable")
            return Decision(d.end, tuple(d.actions), int(d.cost)), list(d.candidates)
        cost, actions, end = _solve(planner, env, state, goal_of(task))
        myopic = Decision(end, actions, cost)
        if self.generator == ALG1:  # the protocol's original call: every domain has it
            cands = env.alternate_goal_states(state, task, actions, end, limit)
        else:
            cands = env.alternate_goal_states(
                state, task, actions, end, limit, generator=self.generator
            )
        return myopic, cands

    def _native_oracle(self, env: Env, state: State, task: Task) -> Decision | None:
        """The oracle's decision in one native call where the planner offers it (Alg. 1's
        candidates, the exact V_AP of this planner): the same choice and stats."""
        planner = _backend(self.planner, env)
        est = self.estimator
        if not (self.exact_ends and self.generator == ALG1 and isinstance(est, ExactVAP)):
            return None
        if self.accept != "all":
            return None
        if est.planner not in (None, self.planner) or not has(planner, Capability.EXACT_DECIDE):
            return None
        d = planner.exact_decide(env, state, task, goal_of(task), self.max_candidates, self.weight)
        if d is None:
            return None
        stats: dict[str, Any] = {"candidates": d.total, "chosen": d.chosen}
        if d.total > 1:
            stats |= {"estimate": d.estimate, "myopic_estimate": d.myopic_estimate}
        return Decision(d.end, tuple(d.actions), d.cost, stats)

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        fused = self._native_oracle(env, state, task)
        if fused is not None:
            return fused
        myopic, cands = self.candidates(env, state, task)
        if len(cands) == 1:  # G_tau = {pi's end state}: nothing to choose, no estimate needed
            return Decision(
                myopic.end_state, myopic.actions, myopic.cost, {"candidates": 1, "chosen": 0}
            )
        planner = _backend(self.planner, env)
        plans = None
        if self.exact_ends:
            plans, best, stats = self._oracle_choice(env, state, myopic, cands, planner)
        elif len(cands) >= self.prune_from and _prunes(planner, self.estimator):
            # the same choice, fewer candidates planned
            estimates = self._estimate(env, cands)
            wv = np.where(self._accepted(estimates), self.weight * estimates, np.inf)
            costs = _pruned_costs(planner, env, state, cands, myopic.cost, wv)
            best, stats = self._pick(costs, estimates)
        else:
            rest = _candidate_costs(planner, env, state, cands[1:])
            costs = np.concatenate([[myopic.cost], np.asarray(rest, dtype=np.float64)])
            best, stats = self._choose(env, cands, costs)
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

    def _oracle_choice(
        self, env: Env, state: State, myopic: Decision, cands: list[State], planner: Planner
    ) -> tuple[list, int, dict[str, Any]]:
        """The oracle's (plans, chosen index, stats): every candidate planned and scored at its
        end state, or the same choice by
        :func:`_pruned_oracle` where the planners give bounds (``plans[i]`` None for a
        candidate it never planned)."""
        first = (myopic.cost, myopic.actions, myopic.end_state)
        pruned = _pruned_oracle(
            planner, self.estimator, env, state, first, cands, self.weight, self.prune_from,
            self.accept,
        )  # fmt: skip
        if pruned is not None:
            plans, costs, estimates = pruned
            best, stats = self._pick(costs, estimates)
            return plans, best, stats
        plans = [first, *_candidate_plans(planner, env, state, cands[1:])]
        costs = np.array([p[0] for p in plans], dtype=np.float64)
        best, stats = self._choose(env, [p[2] for p in plans], costs)
        return plans, best, stats

    def _choose(
        self, env: Env, scored: Sequence[State], costs: np.ndarray
    ) -> tuple[int, dict[str, Any]]:
        """Index of argmin(costs + weight x estimates) (0 unless strictly better), its stats."""
        return self._pick(costs, self._estimate(env, scored, costs))

    def _estimate(
        self, env: Env, scored: Sequence[State], costs: np.ndarray | None = None
    ) -> np.ndarray:
        """The estimates of ``scored``: float64 (N,). Each state is scored as the next task
        meets it, ``env.settle(state)`` (the restaurant's customers consume what was served;
        the blockworld's is the identity). With ``costs``, an exact estimator may prune
        (:func:`_bounded_exact`)."""
        scored = [env.settle(s) for s in scored]
        w, estimates = self.weight, None
        if costs is not None and self.accept == "all":  # the bound prunes on the totals alone
            # argmin(costs + w V) = argmin(costs / w + V): the pruning works on the latter
            scaled = costs if w == 1 else costs / w
            estimates = _bounded_exact(self.estimator, env, scored, scaled)
        if estimates is None:
            estimates = self.estimator(env, scored)
        estimates = np.asarray(estimates, dtype=np.float64).reshape(-1)
        if estimates.shape != (len(scored),):
            raise AntplanError(
                f"estimator returned {estimates.shape[0]} values for {len(scored)} states"
            )
        return estimates

    def _pick(self, costs: np.ndarray, estimates: np.ndarray) -> tuple[int, dict[str, Any]]:
        """argmin(costs + weight x estimates), ties to the myopic end state, and its stats."""
        w = self.weight
        total = costs + estimates if w == 1 else costs + w * estimates
        total = np.where(self._accepted(estimates), total, np.inf)
        best = int(np.argmin(total))
        if not total[best] < total[0]:
            best = 0  # ties (and NaN-free equality) keep the myopic end state and plan
        stats = {
            "chosen": best,
            "estimate": float(estimates[best]),
            "myopic_estimate": float(estimates[0]),
        }
        return best, stats

    def _accepted(self, estimates: np.ndarray) -> np.ndarray:
        """Which candidates may be chosen (the myopic end state always): bool (N,)."""
        ok = np.ones(len(estimates), dtype=bool)
        if self.accept == "below-myopic":
            ok[1:] = estimates[1:] < estimates[0]
        return ok


class Prepared:
    """A policy that first prepares the start state (section VI, Eq. 4), then runs ``inner``."""

    def __init__(
        self,
        name: str,
        inner: Myopic | Anticipatory,
        estimator: ValueEstimator,
        iterations: int,
        planner: Planner | None = None,
        method: str = "hill-climb",
    ):
        self.name = name
        self.inner = inner
        self.estimator = estimator
        self.iterations = iterations
        self.planner = planner
        self.method = method
        self.prep_key = "exact" if getattr(estimator, "exact", False) else "learned"

    def prepare(self, env: Env, state: State, rng: np.random.Generator):
        from antplan.anticipation.prepare import prepare

        return prepare(
            env,
            state,
            self.estimator,
            self.iterations,
            rng,
            planner=self.planner,
            method=self.method,
        )

    def __call__(self, env: Env, state: State, task: Task) -> Decision:
        return self.inner(env, state, task)


def candidate_generator(domain: str, text: str) -> str:
    """The canonical spelling of candidate generator ``text`` in ``domain`` (one-line
    :class:`AntplanError` unless the domain offers it; a domain that declares no
    ``candidate_generators`` offers ``alg1`` only)."""
    from antplan.domains import get_domain

    known = getattr(get_domain(domain), "candidate_generators", None) or {ALG1: (0, "Alg. 1")}
    return str(parse_generator(text, known))


WEIGHTED = ("ap", "prep-ap", "oracle-ap", "oracle-prep", "oracle-h")
"""The policies that choose by cost + w V: ``NAME@wW`` runs one at weight ``W`` whatever the
experiment's weight (e.g. ``ap@w1``, the paper's cost + V beside the follow-up's cost + 5 V)."""


def parse_policy(name: str) -> tuple[str, float | None]:
    """``(policy, weight)`` of a policy name, ``weight`` None unless it is ``NAME@wW``; a
    one-line :class:`AntplanError` for an unknown policy or a bad weight."""
    base, sep, tail = name.partition("@")
    if base not in ALL_POLICIES:
        raise AntplanError(f"unknown planner '{name}' (known: {', '.join(ALL_POLICIES)})")
    if not sep:
        return base, None
    if base not in WEIGHTED:
        raise AntplanError(f"planner '{name}': only {', '.join(WEIGHTED)} take a weight (NAME@wW)")
    try:
        weight = float(tail[1:]) if tail.startswith("w") else float("nan")
    except ValueError:
        weight = float("nan")
    if not 0 < weight < 1e6:
        raise AntplanError(f"planner '{name}': expected NAME@wW with W a number above 0")
    return base, weight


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
    prep_method: str = "hill-climb",
    ap_weight: float = 1.0,
    accept: str = "all",
):
    """The sequence policy called ``name`` (one of :data:`POLICY_NAMES` or
    :data:`EXTRA_POLICIES`) on backend ``planner`` (default: each env's domain default
    backend); :data:`LEARNED` ones need ``estimator``. ``generator`` widens every A.P. policy's
    candidates (``alg1``: Alg. 1); ``oracle-h`` scores them with the myopic ``horizon``-task
    cost (:mod:`antplan.anticipation.horizon`, ``horizon_samples`` rollouts). The learned prep
    policies prepare with ``prep_method`` (:data:`antplan.anticipation.prepare.METHODS`) for
    ``prep_iterations`` rounds or steps; ``oracle-prep`` hill-climbs on the exact V_AP, for
    :data:`ORACLE_PREP_ROUNDS` rounds when ``prep_method`` is not ``hill-climb``. Every A.P.
    policy scores plan cost + ``ap_weight`` x V (the paper: 1; ``NAME@wW``: W) and chooses
    among the candidates ``accept`` allows (:data:`ACCEPT_RULES`)."""
    from antplan.anticipation.prepare import METHODS

    label = name
    name, weight = parse_policy(name)
    ap_weight = ap_weight if weight is None else weight
    if prep_method not in METHODS:
        known = ", ".join(METHODS)
        raise AntplanError(f"preparation method '{prep_method}': expected one of {known}")
    if name == "myopic":
        return Myopic(planner)
    opts = {"max_candidates": max_candidates, "generator": generator, "weight": ap_weight}
    opts["accept"] = accept
    policy = _policy(name, estimator, planner, opts, prep_iterations, prep_method,
                     horizon, horizon_samples)  # fmt: skip
    policy.name = label
    return policy


def _policy(name, estimator, planner, opts, prep_iterations, prep_method, horizon, samples):
    """:func:`make_planner`'s policy ``name`` (a known base name) with the A.P. options."""
    if name == "oracle-h":
        from antplan.anticipation.horizon import horizon_estimator

        est = horizon_estimator(horizon, samples, planner)
        return Anticipatory(est, planner, name="oracle-h", exact_ends=True, **opts)
    if name in ORACLES:
        est = exact_estimator(planner)
        ap = Anticipatory(est, planner, name="oracle-ap", exact_ends=True, **opts)
        if name == "oracle-ap":
            return ap
        if prep_method != "hill-climb":  # the exact V_AP hill-climbs (see ORACLE_PREP_ROUNDS)
            return Prepared(name, ap, est, ORACLE_PREP_ROUNDS, planner)
        return Prepared(name, ap, est, prep_iterations, planner, prep_method)
    if estimator is None:
        raise AntplanError(f"planner '{name}' needs a learned estimator (a model)")
    if name == "ap":
        return Anticipatory(estimator, planner, **opts)
    inner = (
        Myopic(planner)
        if name == "prep-myopic"
        else Anticipatory(estimator, planner, name="ap", **opts)
    )
    return Prepared(name, inner, estimator, prep_iterations, planner, prep_method)
