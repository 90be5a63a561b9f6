"""The learned A.P.'s branch and bound over its candidates' plan costs (``_pruned_costs``: a
planner with ``target_bounds`` and ``plan_ends``) and the oracle's over plan costs and exact
V_AP (``_pruned_oracle``: also ``end_bounds``) decide exactly as planning (and scoring) every
candidate, and plan fewer of them. Restaurant states, crowded ones included (a ``clear`` of 5
objects has thousands of candidates)."""

import numpy as np
import pytest

from antplan.anticipation.planners import Anticipatory, exact_estimator
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State
from antplan.planning import get_planner
from markers import requires_native
from planner_helpers import Plain, PlanCounting, walk

DOMAIN = get_domain("restaurant")


def learned(env, states):
    """A state-dependent stand-in estimator: objects far from the serving tables cost."""
    return np.array([sum((c * 37 + o * 11) % 23 for o, c in enumerate(s.where)) for s in states],
                    dtype=np.float64)  # fmt: skip


def _decisions(env, rng, n):
    crowded = State(tuple([m.COUNTERTOP] * 5 + [m.DISHWASHER] * 4 + [3, 4, 5]))
    tasks = [t for t, _ in env.tasks]
    clear = [t for t in tasks if str(t).startswith("clear")]
    out = [(crowded, t) for t in clear]
    for _ in range(n):
        start = walk(env, env.random_state(rng), rng, int(rng.integers(0, 6)))
        out.append((start, tasks[int(rng.integers(len(tasks)))]))
    return out


@requires_native
@pytest.mark.parametrize("generator, weight", [("alg1", 1.0), ("followup:1", 5.0)])
def test_pruned_choice_equals_planning_every_candidate(generator, weight):
    native = get_planner("native", domain="restaurant")
    rng = np.random.default_rng(3)
    counted = PlanCounting(native)
    fast = Anticipatory(learned, counted, generator=generator, weight=weight, max_candidates=800)
    slow = Anticipatory(learned, Plain(native), generator=generator, weight=weight,
                        max_candidates=800)  # fmt: skip
    total = 0
    for seed in (20000, 20001):
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        for state, task in _decisions(env, rng, 12):
            a, b = fast(env, state, task), slow(env, state, task)
            assert (a.cost, a.actions, a.end_state, a.stats) == (b.cost, b.actions, b.end_state,
                                                                 b.stats)  # fmt: skip
            total += a.stats["candidates"] - 1
    assert total > 1000 and counted.planned < total / 4  # most candidates never planned


class Limited(PlanCounting):
    """``plan_ends`` reaches a resource limit on the first candidate it plans."""

    def plan_ends(self, env, state, targets):
        self.planned += len(targets)
        if self.planned >= 1:
            raise AntplanError("native planner: memory limit (1 MB) reached (an exact goal)")
        return self.inner.plan_ends(env, state, targets)


@requires_native
@pytest.mark.parametrize("policy", ["ap", "oracle-ap"])
def test_a_limit_on_a_candidate_stops_the_decision(policy):
    """No candidate is silently left out: a planner that gives up on one is an error that
    names the limit (the evaluation adds the map, sequence, policy and task)."""
    native = get_planner("native", domain="restaurant")
    env = DOMAIN.generate(20000, DOMAIN.default_config())
    est = learned if policy == "ap" else exact_estimator(native)
    rng, stopped = np.random.default_rng(4), 0
    for state, task in _decisions(env, rng, 10):
        limited = Limited(native)
        pol = Anticipatory(est, limited, exact_ends=policy == "oracle-ap", max_candidates=200)
        try:
            pol(env, state, task)
        except AntplanError as exc:
            assert str(exc) == "native planner: memory limit (1 MB) reached (an exact goal)"
            stopped += 1
        else:
            assert limited.planned == 0  # decided without planning a candidate
    assert stopped >= 3


@requires_native
@pytest.mark.parametrize("weight", [1.0, 5.0])
def test_pruned_oracle_equals_planning_and_scoring_every_candidate(weight):
    """On an antplan-v1 map, where its shares were measured. (On the followup world's map
    20001 the myopic ``clear countertop`` of the crowded state piles 9 objects on the
    dishwasher, and the exact ``clear dishwasher`` from such a pile takes the native planner
    tens of seconds on either world's map: minutes for this test; issue 24, item 1.)"""
    native = get_planner("native", domain="restaurant")
    rng = np.random.default_rng(5)
    counted = PlanCounting(native)
    fast = Anticipatory(exact_estimator(native), counted, exact_ends=True, weight=weight,
                        max_candidates=300)  # fmt: skip
    slow = Anticipatory(exact_estimator(Plain(native)), Plain(native), exact_ends=True,
                        weight=weight, max_candidates=300)  # fmt: skip
    total = 0
    env = DOMAIN.generate(20001, DOMAIN.config_from_json({"world": "antplan-v1"}))
    for state, task in _decisions(env, rng, 10):
        a, b = fast(env, state, task), slow(env, state, task)
        assert (a.cost, a.actions, a.end_state, a.stats) == (b.cost, b.actions, b.end_state,
                                                             b.stats)  # fmt: skip
        total += a.stats["candidates"] - 1
    # weight 5 multiplies the V_AP bound's slack by 5: fewer are pruned
    assert total > 500 and counted.planned < total * (0.5 if weight == 1 else 0.9)


@requires_native
def test_end_bounds_bound_every_end_state():
    """``end_bounds`` is below the exact task costs at the settled end of every candidate's
    plan, wherever the robot ends."""
    from antplan.anticipation.cost import task_costs

    native = get_planner("native", domain="restaurant")
    env = DOMAIN.generate(20002, DOMAIN.default_config())
    goals = [t.goal() for t, _ in env.tasks]
    pol = Anticipatory(learned, native, max_candidates=30)
    rng, checked = np.random.default_rng(6), 0
    for state, task in _decisions(env, rng, 6)[-6:]:
        cands = pol.candidates(env, state, task)[1]
        ends = [end for _, end in native.plan_ends(env, state, cands)]
        exact = task_costs(env, [env.settle(e) for e in ends], native)
        bounds = native.end_bounds(env, cands, goals)
        assert (bounds <= exact).all() and (bounds > 0).any()
        checked += len(cands)
    assert checked > 20


def test_an_unsolvable_candidate_in_a_batch_names_the_environment():
    from types import SimpleNamespace

    from antplan.anticipation.planners import _candidate_plans

    batch = SimpleNamespace(plan_ends=lambda env, state, cands: [(-1, c) for c in cands])
    with pytest.raises(
        AntplanError, match="^environment 7: an alternate goal state is unsolvable$"
    ):
        _candidate_plans(batch, SimpleNamespace(seed=7), None, ["s1"])
