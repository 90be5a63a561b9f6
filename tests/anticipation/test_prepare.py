"""Preparation (hill-climbing, paper VI) against the plain sequential algorithm."""

import numpy as np
import pytest

from antplan.anticipation.prepare import prepare
from antplan.planning.simulate import simulate
from prepare_helpers import hash_estimator, sequential_prepare


def _planner():
    from antplan.planning import get_planner

    return get_planner()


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
