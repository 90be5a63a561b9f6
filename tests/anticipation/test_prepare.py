"""Preparation (hill-climbing, paper VI) against the plain sequential algorithm."""

import zlib

import numpy as np
import pytest

from antplan.anticipation.prepare import prepare
from antplan.planning.simulate import simulate


def _planner():
    from antplan.planning import get_planner

    return get_planner()


def hash_estimator(env, states):
    return np.array([600.0 * (zlib.crc32(repr(s.blocks).encode()) % 1000) / 1000 for s in states])


def sequential_prepare(env, state, est, iterations, rng, planner):
    """The algorithm as the paper states it: one task, one plan, one comparison per round."""
    probs = np.array([p for _, p in env.tasks])
    tasks = rng.choice(len(env.tasks), size=iterations, p=probs)
    current, value, cost = state, est(env, [state])[0], 0
    for t in tasks:
        result = planner.solve(env, current, env.tasks[int(t)][0].goal())
        trace = simulate(env, current, result.actions)
        best = None
        running = 0
        for i, a in enumerate(result.actions):
            running += env.apply(trace.states[i], a)[1]
            if a[0] == "place":
                v = est(env, [trace.states[i + 1]])[0]
                if best is None or v < best[0]:
                    best = (v, trace.states[i + 1], running)
        if best is not None and best[0] < value:
            value, current, cost = best[0], best[1], cost + best[2]
    return current, value, cost


def test_prepare_equals_the_sequential_algorithm(envs):
    p = _planner()
    for env in envs[:3]:
        start = env.random_state(np.random.default_rng(env.seed))
        prep = prepare(env, start, hash_estimator, 40, np.random.default_rng(9), planner=p)
        state, value, cost = sequential_prepare(
            env, start, hash_estimator, 40, np.random.default_rng(9), p
        )
        assert prep.state == state and prep.cost == cost
        assert prep.trace[-1] == pytest.approx(value)
        assert prep.moves > 0
        trace = simulate(env, start, prep.actions)
        assert trace.end == prep.state and trace.cost == prep.cost
        assert (np.diff(prep.trace) <= 0).all() and prep.trace[-1] <= prep.initial_estimate


def test_prepare_with_no_iterations_stays(env):
    s = env.random_state(np.random.default_rng(0))
    prep = prepare(env, s, hash_estimator, 0, np.random.default_rng(0), planner=_planner())
    assert prep.state == s and prep.cost == 0 and prep.actions == () and len(prep.trace) == 0
