"""Preparation's options at their edges: the refusal of an unknown method lists the methods,
annealing accepts legs of one object, and its documented defaults (the env's domain backend,
seed 0 of the annealing stream) are the ones used."""

import numpy as np
import pytest

from antplan.anticipation import prepare as prep
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.planning import get_planner
from antplan.planning.simulate import simulate


def blocks_estimator(env, states):
    """Lower when blocks sit at low location indices: annealing has somewhere to go."""
    return np.array([float(sum(s.blocks)) for s in states])


def _same(a, b):
    return (a.state, a.actions, a.cost, a.moves) == (b.state, b.actions, b.cost, b.moves) and (
        a.trace.tobytes() == b.trace.tobytes()
    )


def test_an_unknown_method_is_refused_listing_the_methods():
    env = generate(0)
    with pytest.raises(AntplanError) as exc:
        prep.prepare(env, env.initial_state, blocks_estimator, 5, method="greedy")
    assert str(exc.value) == "preparation method 'greedy': expected one of hill-climb, anneal"


def test_a_leg_of_one_object_is_accepted_and_zero_refused():
    env = generate(1)
    start = env.random_state(np.random.default_rng(1))
    planner = get_planner()
    p = prep.anneal(
        env, start, blocks_estimator, 60, np.random.default_rng(2), planner=planner, leg=1
    )
    trace = simulate(env, start, p.actions)
    assert trace.end == p.state and trace.cost == p.cost
    with pytest.raises(AntplanError) as exc:
        prep.anneal(env, start, blocks_estimator, 5, planner=planner, leg=0)
    assert str(exc.value) == "annealing leg: expected >= 1, got 0"


def test_anneal_defaults_to_the_env_domain_backend(monkeypatch):
    import antplan.planning as planning

    env = generate(2)
    start = env.random_state(np.random.default_rng(5))
    asked = []

    def recording(*args, **kwargs):
        asked.append(kwargs.get("domain"))
        return get_planner(*args, **kwargs)

    monkeypatch.setattr(planning, "get_planner", recording)
    rng = np.random.default_rng(3)
    a = prep.anneal(env, start, blocks_estimator, 80, rng)
    assert asked == [env.domain]
    b = prep.anneal(
        env, start, blocks_estimator, 80, np.random.default_rng(3), planner=get_planner()
    )
    assert _same(a, b)


def test_anneal_defaults_to_seed_0_of_its_own_stream():
    env = generate(3)
    start = env.random_state(np.random.default_rng(7))
    planner = get_planner()

    def run(rng):
        return prep.anneal(env, start, blocks_estimator, 40, rng, planner=planner)

    def stream(seed):
        return np.random.default_rng(np.random.SeedSequence([seed, prep._ANNEAL_TAG]))

    default = run(None)
    assert _same(default, run(stream(0)))
    assert default.trace.tobytes() != run(stream(1)).trace.tobytes()  # the seed matters
