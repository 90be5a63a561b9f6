"""Myopic, A.P. (Alg. 1) and oracle A.P. against slow, obvious re-computations."""

import zlib

import numpy as np
import pytest

from antplan.anticipation.cost import anticipatory_cost
from antplan.anticipation.planners import (
    LEARNED,
    ORACLES,
    Anticipatory,
    exact_estimator,
    exact_goal_costs,
    make_planner,
)
from antplan.domains.blockworld import generate
from antplan.planning.simulate import validate
from markers import requires_native


def _planner(name=None):
    """The default optimal planner (native when built, else Fast Downward) or ``name``."""
    from antplan.planning import get_planner

    return get_planner(name)


def hash_estimator(env, states):
    """Deterministic pseudo-random estimates in [0, 600) (ignores the robot)."""
    return np.array([600.0 * (zlib.crc32(repr(s.blocks).encode()) % 1000) / 1000 for s in states])


def zero_estimator(env, states):
    return np.zeros(len(states))


def _sequence(env, planner, n, seed):
    rng = np.random.default_rng(seed)
    state = env.random_state(rng)
    tasks = [env.tasks[int(rng.integers(len(env.tasks)))][0] for _ in range(n)]
    out = []
    for task in tasks:
        d = planner(env, state, task)
        trace = validate(env, state, d.actions, task.goal())
        assert trace.cost == d.cost and trace.end == d.end_state
        out.append((state, task, d))
        state = d.end_state
    return out


def test_ap_never_returns_a_plan_that_fails_the_task(envs):
    p = _planner()
    ap = make_planner("ap", hash_estimator, p)
    chose_other = 0
    for env in envs[:4]:
        for _state, task, d in _sequence(env, ap, 5, env.seed):
            chose_other += d.stats["chosen"] != 0
            assert env.satisfies(d.end_state, task.goal())
    assert chose_other > 0  # the test exercised non-myopic choices


def test_ap_with_zero_estimator_has_myopics_cost_and_states(envs):
    p = _planner()
    ap, my = make_planner("ap", zero_estimator, p), make_planner("myopic", None, p)
    for env in envs[:4]:
        a, m = _sequence(env, ap, 6, 1), _sequence(env, my, 6, 1)
        assert [x[2].cost for x in a] == [x[2].cost for x in m]
        assert [x[2].end_state for x in a] == [x[2].end_state for x in m]


def test_ap_choice_is_the_argmin_of_planned_cost_plus_estimate(envs):
    p = _planner()
    ap = Anticipatory(hash_estimator, p)
    for env in envs[:3]:
        for state, task, d in _sequence(env, ap, 4, 5):
            myopic, cands = ap.candidates(env, state, task)
            # slow path: one full plan per candidate
            costs = [myopic.cost] + [p.solve(env, state, env.state_goal(c)).cost for c in cands[1:]]
            totals = np.array(costs, dtype=float) + hash_estimator(env, cands)
            assert d.cost + hash_estimator(env, [cands[d.stats["chosen"]]])[0] == pytest.approx(
                totals.min()
            )
            assert env.satisfies(d.end_state, env.state_goal(cands[d.stats["chosen"]]))


def test_exact_goal_costs_batch_equals_single_solves(envs):
    p = _planner()
    env = envs[1]
    rng = np.random.default_rng(0)
    state = env.random_state(rng)
    goals = [env.state_goal(env.random_state(rng)) for _ in range(5)]
    batch = exact_goal_costs(env, state, goals, p)
    assert list(batch) == [p.solve(env, state, g).cost for g in goals]


def test_oracle_ap_choice_has_lowest_planned_cost_plus_exact_v_ap():
    p = _planner()
    oracle = make_planner("oracle-ap", None, p)
    slow = _planner("python")
    for seed in (20000, 20001):
        env = generate(seed)
        for state, task, d in _sequence(env, oracle, 3, 11):
            myopic, cands = oracle.candidates(env, state, task)
            totals = []
            for c in cands:
                r = p.solve(env, state, env.state_goal(c)) if c != cands[0] else None
                actions = myopic.actions if r is None else r.actions
                trace = validate(env, state, actions, task.goal())
                v = anticipatory_cost(env, [trace.end], slow)[0]
                totals.append(trace.cost + v)
            chosen = d.cost + anticipatory_cost(env, [d.end_state], slow)[0]
            assert chosen == pytest.approx(min(totals))


@requires_native
def test_capability_dispatch_gives_the_same_goal_costs_and_exact_v_ap(envs):
    """The native planner answers in one batch (SOLVE_MANY / COST_MATRIX), the python one is
    looped over: the same numbers either way, and the default backend equals both."""
    from antplan.planning import Capability, get_planner
    from antplan.planning.base import has

    native, python = get_planner("native"), get_planner("python")
    assert has(native, Capability.SOLVE_MANY) and not has(python, Capability.SOLVE_MANY)
    ap = Anticipatory(zero_estimator, native)
    checked = 0
    for env in envs[:4]:
        for state, task, _ in _sequence(env, ap, 3, env.seed):
            goals = [env.state_goal(c) for c in ap.candidates(env, state, task)[1]]
            a = exact_goal_costs(env, state, goals, native)
            b = exact_goal_costs(env, state, goals, python)
            assert a.dtype == b.dtype == np.int64 and np.array_equal(a, b)
            assert np.array_equal(exact_goal_costs(env, state, goals), a)
            checked += len(goals)
    assert checked > 12
    env = envs[0]
    states = env.sample_states(2)
    v = [exact_estimator(p)(env, states) for p in (None, native, python)]
    assert np.array_equal(v[0], v[1]) and np.array_equal(v[1], v[2])


def test_policy_names_and_which_need_a_model():
    from antplan.anticipation.planners import ALL_POLICIES
    from antplan.core.errors import AntplanError

    assert set(ORACLES) | set(LEARNED) | {"myopic"} == set(ALL_POLICIES)
    p = _planner()
    for name in ALL_POLICIES:
        if name in LEARNED:
            with pytest.raises(AntplanError, match="needs a learned estimator"):
                make_planner(name, None, p)
        else:
            assert make_planner(name, None, p).name == name
    with pytest.raises(AntplanError, match="unknown planner 'ff'"):
        make_planner("ff", None, p)
