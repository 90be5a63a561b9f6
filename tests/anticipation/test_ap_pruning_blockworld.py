"""The blockworld's branch and bound (the native planner's ``target_bounds``, ``end_bounds``,
``lower_bounds`` and ``plan_ends``, and its one-call ``decide``): the learned A.P. and the
oracle choose, decision for decision, as planning (and exactly scoring) every candidate, and
the bounds are below the exact values they bound."""

import numpy as np
import pytest

from antplan.anticipation.cost import task_costs, task_goals
from antplan.anticipation.planners import Anticipatory, exact_estimator
from antplan.domains import get_domain
from antplan.planning import get_planner
from antplan.planning.simulate import simulate
from markers import requires_native
from planner_helpers import Plain, PlanCounting

DOMAIN = get_domain("blockworld")


def learned(env, states):
    """A state-dependent stand-in estimator (cost units of a few hundred)."""
    return np.array([sum((b * 37 + i * 11) % 23 for i, b in enumerate(s.blocks)) * 20.0
                     for s in states])  # fmt: skip


def _decisions(env, rng, n):
    tasks = [t for t, _ in env.tasks]
    return [(env.random_state(rng), tasks[int(rng.integers(len(tasks)))]) for _ in range(n)]


@requires_native
@pytest.mark.parametrize("exact, weight", [(False, 1.0), (False, 5.0), (True, 1.0), (True, 5.0)])
def test_pruned_choice_equals_planning_every_candidate(exact, weight):
    native = get_planner("native", domain="blockworld")
    counted = PlanCounting(native)
    est_fast = exact_estimator(native) if exact else learned
    est_slow = exact_estimator(Plain(native)) if exact else learned
    fast = Anticipatory(est_fast, counted, exact_ends=exact, weight=weight, prune_from=3)
    slow = Anticipatory(est_slow, Plain(native), exact_ends=exact, weight=weight)
    rng, total, moved = np.random.default_rng(7), 0, 0
    for seed in (20000, 20005, 20009):
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        for state, task in _decisions(env, rng, 25):
            a, b = fast(env, state, task), slow(env, state, task)
            assert (a.cost, a.actions, a.end_state, a.stats) == (
                b.cost, b.actions, b.end_state, b.stats)  # fmt: skip
            total += a.stats["candidates"] - 1
            moved += a.stats.get("chosen", 0) > 0
    assert total > 100 and counted.planned < total  # some candidates were never planned
    assert moved > 0 or exact  # the stand-in estimator does move A.P. off the myopic state


@requires_native
def test_target_and_end_bounds_are_below_the_exact_values():
    native = get_planner("native", domain="blockworld")
    rng = np.random.default_rng(2)
    for seed in (20001, 20002):
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        goals = task_goals(env)
        for state, task in _decisions(env, rng, 6):
            _, cands = Anticipatory(learned, native).candidates(env, state, task)
            targets = cands[1:]
            if not targets:
                continue
            bounds = native.target_bounds(env, state, targets)
            ends = native.plan_ends(env, state, targets)
            assert (bounds <= [c for c, _ in ends]).all()
            lower = native.end_bounds(env, targets, goals)
            exact = task_costs(env, [end for _, end in ends], native)
            assert (lower <= exact).all()
            for (cost, end), target in zip(ends, targets, strict=True):  # where plans end
                plan = native.solve(env, state, env.state_goal(target))
                assert simulate(env, state, plan.actions).end == end and plan.cost == cost


class Deciding:
    """The native planner, counting its fused oracle decisions."""

    def __init__(self, inner):
        self.inner, self.name, self.decided = inner, inner.name, 0
        self.capabilities = inner.capabilities

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def exact_decide(self, *args):
        self.decided += 1
        return self.inner.exact_decide(*args)


@requires_native
@pytest.mark.parametrize("weight", [1.0, 5.0])
def test_fused_oracle_decision_equals_the_python_oracle(weight):
    """The one-call native oracle (its own plans, candidates, bounds and exact V_AP with the
    environment's memo) decides as the Python oracle that plans and scores every candidate,
    stats included."""
    deciding = Deciding(get_planner("native", domain="blockworld"))
    fused = Anticipatory(exact_estimator(deciding), deciding, exact_ends=True, weight=weight)
    plain = Plain(deciding.inner)
    slow = Anticipatory(exact_estimator(plain), plain, exact_ends=True, weight=weight)
    rng, calls, moved = np.random.default_rng(11), 0, 0
    for seed in (20000, 20004, 20008, 20012):
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        for state, task in _decisions(env, rng, 30):
            a, b = fused(env, state, task), slow(env, state, task)
            assert (a.cost, a.actions, a.end_state, a.stats) == (
                b.cost, b.actions, b.end_state, b.stats)  # fmt: skip
            calls += 1
            moved += a.stats["chosen"] > 0
    assert deciding.decided == calls and moved > 0
