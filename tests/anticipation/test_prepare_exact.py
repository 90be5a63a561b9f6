"""Hill-climbing on the exact V_AP: the fused native climb and the lazy Python path against the
batched algorithm and the plain sequential one, result for result (state, actions, cost, trace),
in both domains; and the waypoints batch against planning and replaying each task."""

import numpy as np
import pytest

from antplan.anticipation.cost import ExactVAP
from antplan.anticipation.prepare import prepare
from antplan.core.types import Capability
from antplan.domains import get_domain
from antplan.planning import get_planner
from antplan.planning.simulate import simulate
from prepare_helpers import hash_estimator, sequential_prepare


class Without:
    """``planner`` without some capabilities (the path taken when a backend lacks them)."""

    def __init__(self, planner, *dropped: Capability):
        self.inner = planner
        self.capabilities = planner.capabilities
        for cap in dropped:
            self.capabilities &= ~cap
        self.name = planner.name

    def __getattr__(self, name):
        return getattr(self.inner, name)


class Opaque:
    """The exact V_AP hidden behind a plain callable: prepare() then runs the batched path."""

    def __init__(self, planner):
        self.inner = ExactVAP(planner)
        self.batches = 0

    def __call__(self, env, states):
        self.batches += 1
        return self.inner(env, states)


def _same(a, b) -> None:
    assert a.state == b.state and a.actions == b.actions and a.cost == b.cost
    assert a.moves == b.moves and a.initial_estimate == b.initial_estimate
    assert np.array_equal(a.trace, b.trace)  # bit for bit


def _rng(*key: int) -> np.random.Generator:
    return np.random.default_rng(list(key))


def _starts(env, n, seed):
    rng = np.random.default_rng(seed)
    return [env.random_state(rng) for _ in range(n)]


@pytest.mark.parametrize("domain, seeds", [("blockworld", (20000, 20003)), ("restaurant", (7,))])
def test_exact_paths_equal_the_batched_algorithm(domain, seeds):
    d = get_domain(domain)
    native = get_planner("native", domain=domain)
    lazy = Without(native, Capability.EXACT_CLIMB, Capability.WAYPOINTS)
    rounds = 200 if domain == "blockworld" else 30
    moved = 0
    for seed in seeds:
        env = d.generate(seed, d.default_config())
        for k, start in enumerate(_starts(env, 6 if domain == "blockworld" else 2, seed)):
            batched = prepare(env, start, Opaque(native), rounds, _rng(seed, k), planner=native)
            for planner in (native, lazy):
                est = ExactVAP(planner)
                fast = prepare(env, start, est, rounds, _rng(seed, k), planner=planner)
                _same(fast, batched)
            trace = simulate(env, start, batched.actions)
            assert trace.end == batched.state and trace.cost == batched.cost
            moved += batched.moves
    assert moved > 0  # the climbs did move


def test_exact_climb_equals_the_sequential_algorithm(envs):
    native = get_planner("native", domain="blockworld")
    for env in envs[:3]:
        start = _starts(env, 1, env.seed)[0]
        est = ExactVAP(native)
        prep = prepare(env, start, est, 60, np.random.default_rng(4), planner=native)
        state, value, cost = sequential_prepare(
            env, start, est, 60, np.random.default_rng(4), native
        )
        assert prep.state == state and prep.cost == cost and prep.trace[-1] == value


def test_exact_climb_memo_gives_the_same_values_as_a_fresh_oracle():
    """The native oracle keeps every scored state's task costs for the env: a second climb
    from another start (reusing them) equals one made by a fresh environment object."""
    d = get_domain("blockworld")
    native = get_planner("native", domain="blockworld")
    env = d.generate(20001, d.default_config())
    a, b = _starts(env, 2, 1)
    prepare(env, a, ExactVAP(native), 100, np.random.default_rng(0), planner=native)
    warm = prepare(env, b, ExactVAP(native), 100, np.random.default_rng(1), planner=native)
    fresh_env = d.generate(20001, d.default_config())
    cold = prepare(fresh_env, b, ExactVAP(native), 100, np.random.default_rng(1), planner=native)
    _same(warm, cold)


@pytest.mark.parametrize("domain", ["blockworld", "restaurant"])
def test_plan_waypoints_equal_the_replayed_plans(domain):
    d = get_domain(domain)
    native = get_planner("native", domain=domain)
    if not native.capabilities & Capability.WAYPOINTS:
        pytest.skip(f"the {domain} native planner has no waypoints batch")
    env = d.generate(3, d.default_config())
    goals = [t.goal() for t, _ in env.tasks]
    for state in _starts(env, 5, 3):
        for goal, ways in zip(goals, native.plan_waypoints(env, state, goals), strict=True):
            plan = native.solve(env, state, goal).actions
            assert ways == env.waypoints(state, plan)


def test_learned_preparation_with_the_waypoints_batch_equals_planning_each_task(envs):
    native = get_planner("native", domain="blockworld")
    plain = Without(native, Capability.WAYPOINTS, Capability.EXACT_CLIMB)
    for env in envs[:4]:
        start = _starts(env, 1, env.seed + 1)[0]
        a = prepare(env, start, hash_estimator, 80, np.random.default_rng(2), planner=native)
        b = prepare(env, start, hash_estimator, 80, np.random.default_rng(2), planner=plain)
        _same(a, b)
        assert a.moves > 0
