"""Preparation's documented defaults (200 rounds, seed 0, the domain's default backend), its
move count, and its one-line refusal of a negative round count."""

import numpy as np
import pytest

from antplan.anticipation.prepare import prepare
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.planning import get_planner


def blocks_estimator(env, states):
    """Lower when blocks sit at low location indices: preparation has somewhere to go."""
    return np.array([float(sum(s.blocks)) for s in states])


def test_defaults_are_200_rounds_seed_0_and_the_domain_backend():
    env = generate(2)
    a = prepare(env, env.initial_state, blocks_estimator)
    b = prepare(
        env,
        env.initial_state,
        blocks_estimator,
        200,
        np.random.default_rng(0),
        planner=get_planner(),
    )
    c = prepare(env, env.initial_state, blocks_estimator, 200, np.random.default_rng(1))
    assert len(a.trace) == 200 and a.moves > 0
    assert (a.state, a.actions, a.cost, a.moves) == (b.state, b.actions, b.cost, b.moves)
    assert np.array_equal(a.trace, b.trace)
    assert (c.state, c.cost) != (a.state, a.cost)  # the seed matters: the test could fail


@pytest.mark.parametrize("seed", [0, 3, 5])
def test_moves_count_the_rounds_that_improved(seed):
    env = generate(seed)
    p = prepare(env, env.initial_state, blocks_estimator, 30, np.random.default_rng(seed))
    values = np.concatenate([[p.initial_estimate], p.trace])
    assert p.moves == int((np.diff(values) < 0).sum())
    flat = prepare(env, env.initial_state, lambda e, s: np.zeros(len(s)), 30)
    assert (flat.moves, flat.cost, flat.actions, flat.state) == (0, 0, (), env.initial_state)


def test_negative_rounds_are_refused_in_one_line():
    env = generate(0)
    with pytest.raises(AntplanError, match=r"^preparation iterations: expected >= 0, got -1$"):
        prepare(env, env.initial_state, blocks_estimator, -1)
