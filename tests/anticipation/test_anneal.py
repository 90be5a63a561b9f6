"""Preparation by simulated annealing (the follow-up's): determinism, validity, batching."""

import numpy as np
import pytest

from antplan.anticipation.prepare import anneal, prepare
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate as generate_blockworld
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.generate import generate
from antplan.planning import get_planner
from antplan.planning.simulate import simulate, validate


def on_countertop(env, states):
    """A known energy: minus the number of objects at the countertop."""
    return np.array([-float(sum(c == m.COUNTERTOP for c in s.where)) for s in states])


class Spy:
    """An estimator that records every state it is asked about."""

    def __init__(self, fn):
        self.fn, self.seen, self.calls = fn, [], 0

    def __call__(self, env, states):
        self.seen += list(states)
        self.calls += 1
        return self.fn(env, states)


@pytest.fixture(scope="module")
def world():
    env = generate(7)
    return env, env.random_state(np.random.default_rng(3)), get_planner(domain="restaurant")


def _run(world, seed, iterations=600, **kw):
    env, start, planner = world
    return anneal(
        env, start, on_countertop, iterations, np.random.default_rng(seed), planner=planner, **kw
    )


def _same(a, b):
    return (a.state, a.actions, a.cost, a.moves) == (b.state, b.actions, b.cost, b.moves) and (
        a.trace.tobytes() == b.trace.tobytes()
    )


def test_deterministic_under_a_seed_and_different_across_seeds(world):
    a, b, c = _run(world, 1), _run(world, 1), _run(world, 2)
    assert _same(a, b)
    assert a.trace.tobytes() != c.trace.tobytes()


def test_batching_does_not_change_the_chain(world):
    env, start, planner = world
    one, many = Spy(on_countertop), Spy(on_countertop)
    a = anneal(env, start, one, 600, np.random.default_rng(5), planner=planner, max_batch=1)
    b = anneal(env, start, many, 600, np.random.default_rng(5), planner=planner, max_batch=64)
    assert _same(a, b)
    assert one.calls == 601 and many.calls < one.calls  # fewer, larger estimator calls


def test_never_accepts_an_invalid_state_and_the_plan_replays(world):
    env, start, planner = world
    spy = Spy(on_countertop)
    prep = anneal(env, start, spy, 1500, np.random.default_rng(8), planner=planner)
    for s in spy.seen:  # every proposal (a superset of the accepted states) is valid
        env.check_state(s)
    trace = validate(env, start, prep.actions, env.state_goal(prep.state))
    assert trace.end == prep.state and trace.cost == prep.cost
    assert prep.trace.shape == (1500,) and prep.moves > 0 and prep.method == "anneal"
    # at least as good as the start by the known energy (here: strictly better)
    assert on_countertop(env, [prep.state])[0] <= prep.initial_estimate
    assert on_countertop(env, [prep.state])[0] < on_countertop(env, [start])[0]
    assert on_countertop(env, [prep.state])[0] == prep.trace.min()


class Broken:
    """The restaurant env with a relocate that puts an object at container 99."""

    def __init__(self, env):
        self._env = env

    def __getattr__(self, name):
        return getattr(self._env, name)

    def relocate(self, state, rng):
        return type(state)((99,) + state.where[1:], *[getattr(state, f) for f in _REST])


_REST = ("robot", "held", "dirty", "water", "coffee", "machine_water", "sandwich", "fruit")


def test_a_proposal_the_simulator_rejects_is_an_error(world):
    env, start, planner = world
    with pytest.raises(AntplanError, match="where.bowl1"):
        anneal(Broken(env), start, on_countertop, 10, planner=planner)


def test_bad_options_and_an_env_without_relocate(world):
    env, start, planner = world
    with pytest.raises(AntplanError, match="^preparation method 'bogus': expected one of"):
        prepare(env, start, on_countertop, 10, method="bogus", planner=planner)
    for kw, field in (({"iterations": -1}, "iterations"), ({"max_batch": 0}, "max_batch")):
        with pytest.raises(AntplanError, match=field):
            anneal(env, start, on_countertop, planner=planner, **{"iterations": 5, **kw})

    class NoRelocate(Broken):
        relocate = None

    with pytest.raises(AntplanError, match="has no relocate"):
        anneal(NoRelocate(env), start, on_countertop, 5, planner=planner)


def test_prepare_dispatches_to_anneal(world):
    env, start, planner = world
    a = prepare(
        env, start, on_countertop, 300, np.random.default_rng(4), planner=planner, method="anneal"
    )
    assert _same(a, _run(world, 4, iterations=300))


def test_walk_cost_is_at_least_the_direct_optimal_cost(world):
    env, start, planner = world
    prep = _run(world, 9, iterations=12, walk_cost=True)
    assert prep.walk_cost is not None and prep.walk_cost >= 0
    if len(env.stepping_stones(start, prep.state, 6)) == 1:  # one leg: the plan is optimal
        assert prep.walk_cost >= prep.cost


def test_stepping_stones_change_few_objects_each():
    env = generate(7)
    rng = np.random.default_rng(0)
    a, b = env.random_state(rng), env.random_state(rng)
    b = type(b)(b.where, b.robot, -1, a.dirty, m.JARS, 0, a.machine_water)
    stones = env.stepping_stones(a, b, 3)
    assert env.state_goal(stones[-1]) == env.state_goal(b)
    prev = a
    for s in stones:
        env.check_state(s)
        changed = [
            o
            for o in range(m.N_OBJECTS)
            if prev.where[o] != s.where[o] or (prev.water ^ s.water) >> o & 1
        ]
        assert len(changed) <= 3
        prev = s
    assert len(stones) > 1  # a random pair differs in more than 3 objects


def test_blockworld_relocate_and_anneal():
    env = generate_blockworld(0)
    start = env.random_state(np.random.default_rng(1))
    rng = np.random.default_rng(2)
    for _ in range(50):
        s = env.relocate(start, rng)
        env.check_state(s)
        assert sum(p != q for p, q in zip(s.blocks, start.blocks, strict=True)) == 1
        assert s.robot == next(q for p, q in zip(start.blocks, s.blocks, strict=True) if p != q)

    def energy(env, states):  # prefer blocks on low-numbered locations
        return np.array([float(sum(s.blocks)) for s in states])

    prep = anneal(env, start, energy, 200, np.random.default_rng(3), planner=get_planner())
    trace = simulate(env, start, prep.actions)
    assert trace.end == prep.state and trace.cost == prep.cost
    assert energy(env, [prep.state])[0] <= energy(env, [start])[0]


def test_no_iterations_walk_nothing(world):
    """walk_cost sums the plans of the accepted moves: none accepted, nothing walked."""
    prep = _run(world, 9, iterations=0, walk_cost=True)
    assert prep.moves == 0 and prep.walk_cost == 0


def test_a_planner_failing_on_a_leg_is_a_lowercase_one_line_error(world):
    from antplan.anticipation.prepare import _plan_to
    from antplan.core.types import PlanResult, Status

    class Failing:
        name, capabilities = "failing", get_planner().capabilities

        def solve(self, env, state, goal):
            return PlanResult(Status.UNSOLVABLE)

    env, start, _ = world
    with pytest.raises(AntplanError, match=r"no plan to a prepared state \(unsolvable\)$"):
        _plan_to(env, Failing(), start, start)
