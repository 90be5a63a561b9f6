"""Issue 15: wider candidate sets in the A.P. policies, and the horizon value V_H."""

import numpy as np
import pytest

from antplan.anticipation.cost import anticipatory_cost
from antplan.anticipation.horizon import horizon_cost, horizon_estimator
from antplan.anticipation.planners import Anticipatory, exact_estimator, make_planner
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import WorldConfig, generate
from antplan.planning import get_planner
from planner_helpers import BASIC


def _decisions(seeds=(20000, 20001, 20002, 20003), per_env=5):
    for seed in seeds:
        env = generate(seed)
        rng = np.random.default_rng(seed + 7)
        for _ in range(per_env):
            state = env.random_state(rng)
            yield env, state, env.tasks[int(rng.integers(len(env.tasks)))][0]


@pytest.mark.parametrize("generator", ["wide:1", "clear:1"])
def test_the_wide_oracle_is_never_above_alg1_on_the_same_decision(generator):
    """Its candidates contain Alg. 1's and it takes the exact argmin: cost + exact V_AP of
    the chosen end state can only be lower or equal."""
    alg1, wide = make_planner("oracle-ap"), make_planner("oracle-ap", generator=generator)
    wider = 0
    for env, state, task in _decisions():
        a, w = alg1(env, state, task), wide(env, state, task)
        va, vw = anticipatory_cost(env, [a.end_state, w.end_state])
        assert w.cost + vw <= a.cost + va + 1e-9
        assert w.stats["candidates"] >= a.stats["candidates"]
        wider += w.stats["candidates"] > a.stats["candidates"]
    assert wider >= 10  # not vacuous: the oracle did choose among more candidates


class Counting:
    """An estimator (exact V_AP) and a planner wrapper counting the batches they get."""

    def __init__(self):
        self.inner, self.batches = exact_estimator(), []

    def __call__(self, env, states):
        self.batches.append(len(states))
        return self.inner(env, states)


class CountingPlanner:
    def __init__(self, inner):
        self.inner, self.name, self.capabilities = inner, inner.name, inner.capabilities & BASIC
        self.many = []

    def solve(self, env, state, goal):
        return self.inner.solve(env, state, goal)

    def solve_many(self, env, state, goals):
        self.many.append(len(goals))
        return self.inner.solve_many(env, state, goals)


def test_learned_ap_scores_all_wide_candidates_in_one_batch_with_one_cost_batch():
    est, planner = Counting(), CountingPlanner(get_planner())
    ap = Anticipatory(est, planner, generator="wide:1")
    checked = 0
    for env, state, task in _decisions(per_env=3):
        est.batches.clear()
        planner.many.clear()
        n = ap.candidates(env, state, task)[1]
        d = ap(env, state, task)
        if len(n) > 1:
            assert est.batches == [len(n)] and planner.many == [len(n) - 1]
            assert d.stats["candidates"] == len(n)
            checked += 1
    assert checked >= 5


def test_horizon_1_monte_carlo_converges_to_the_exact_v_ap():
    """On a small world (3 regions), 4,000 sampled tasks per state put the plain Monte Carlo
    V_1 within 3 % of the exact V_AP (its standard error is about 0.5 % there)."""
    world = WorldConfig(extra_regions=(1, 1), tasks=(6, 6))
    env = generate(10, world)
    states = env.sample_states(4)
    exact = anticipatory_cost(env, states)
    mc = horizon_cost(env, states, 1, samples=4000, seed=3, mc=True)
    assert np.all(np.abs(mc - exact) <= 0.03 * exact)
    few = horizon_cost(env, states, 1, samples=5, seed=3, mc=True)
    assert np.abs(mc - exact).mean() < np.abs(few - exact).mean()  # more samples, closer
    assert np.array_equal(horizon_cost(env, states, 1), exact)  # H = 1 is exact by default


def test_horizon_2_is_seeded_and_its_two_estimators_agree():
    env = generate(20000)
    states = env.sample_states(3)
    a = horizon_cost(env, states, 2, samples=300, seed=1)
    assert np.array_equal(a, horizon_cost(env, states, 2, samples=300, seed=1))
    plain = horizon_cost(env, states, 2, samples=3000, seed=2, mc=True)
    assert np.all(np.abs(a - plain) <= 0.05 * plain)
    assert np.all(a > anticipatory_cost(env, states))  # two tasks cost more than one
    est = horizon_estimator(2, 50)
    assert np.array_equal(est(env, states), est(env, states))


@pytest.mark.parametrize(("h", "m"), [(0, 10), (11, 10), (2, 0), (True, 10)])
def test_bad_horizons_are_one_line_errors(h, m):
    with pytest.raises(AntplanError, match="expected"):
        horizon_cost(generate(20000), [], h, m)


def test_oracle_h_at_horizon_1_is_oracle_ap():
    a, h = make_planner("oracle-ap"), make_planner("oracle-h", horizon=1)
    for env, state, task in _decisions(per_env=3):
        assert a(env, state, task) == h(env, state, task)
