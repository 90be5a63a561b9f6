"""V_H (anticipation/horizon.py): the planner argument reaches every stage, the rollouts add
up their tasks, the seed is masked to 63 bits, and the estimator seeds by the first state."""

import dataclasses

import numpy as np
import pytest

from antplan.anticipation import horizon
from antplan.anticipation.cost import anticipatory_cost, task_costs
from antplan.anticipation.horizon import horizon_cost, horizon_estimator
from antplan.core.types import Capability
from antplan.domains.blockworld import WorldConfig, generate
from antplan.planning import cost_matrix, get_planner, solve_many
from antplan.planning.simulate import simulate


class Doubled:
    """A planner whose every cost is twice the default planner's (the same plans): V_H under
    it is exactly twice V_H under the default, unless some stage ignores it."""

    capabilities = Capability.SOLVE | Capability.SOLVE_MANY | Capability.COST_MATRIX
    name = "doubled"

    def __init__(self):
        self.inner = get_planner()

    def solve(self, env, state, goal):
        r = self.inner.solve(env, state, goal)
        return dataclasses.replace(r, cost=None if r.cost is None else 2 * r.cost)

    def solve_many(self, env, state, goals):
        return 2 * solve_many(self.inner, env, state, goals)

    def cost_matrix(self, env, states, goals):
        return 2 * cost_matrix(self.inner, env, states, goals)


@pytest.fixture(scope="module")
def small():
    """A small world (3 regions) and 3 of its states."""
    env = generate(10, WorldConfig(extra_regions=(1, 1), tasks=(6, 6)))
    return env, env.sample_states(3)


@pytest.mark.parametrize(("h", "mc"), [(1, False), (2, False), (3, False), (2, True)])
def test_the_planner_is_used_by_every_stage(small, h, mc):
    env, states = small
    base = horizon_cost(env, states, h, samples=6, seed=4, mc=mc)
    doubled = horizon_cost(env, states, h, samples=6, seed=4, planner=Doubled(), mc=mc)
    assert np.all(base > 0)
    np.testing.assert_allclose(doubled, 2 * base, rtol=1e-12)


def test_the_estimator_passes_its_planner_on(small):
    env, states = small
    for h in (1, 2):
        base = horizon_estimator(h, 6)(env, states)
        np.testing.assert_allclose(horizon_estimator(h, 6, Doubled())(env, states), 2 * base)


def _plain_v_h(env, states, draws, mc):
    """V_H by a plain loop over the recorded task sequences: solve, replay, settle, add."""
    planner, out = get_planner(), []
    for s0 in states:
        total = 0.0
        for seq in draws:
            s, cost = s0, 0
            for t in seq[:-1]:
                result = planner.solve(env, s, env.tasks[t][0].goal())
                cost += result.cost
                s = env.settle(simulate(env, s, result.actions).end)
            last = task_costs(env, [s])[0, seq[-1]] if mc else anticipatory_cost(env, [s])[0]
            total += cost + last
        out.append(total / len(draws))
    return np.array(out)


@pytest.mark.parametrize("mc", [False, True])
def test_v_3_is_the_mean_of_its_rollouts_by_a_plain_loop(small, monkeypatch, mc):
    """Three tasks a sequence: the two sampled front tasks add up, the last one is exact
    (or sampled with ``mc``); checked against the sequences the call drew."""
    env, states = small
    drawn, real = [], horizon.draw_tasks

    def recording(env, rng, n):
        drawn.append(real(env, rng, n))
        return drawn[-1]

    monkeypatch.setattr(horizon, "draw_tasks", recording)
    got = horizon_cost(env, states, 3, samples=5, seed=9, mc=mc)
    (draws,) = drawn
    expected = _plain_v_h(env, states, draws.reshape(5, 3).tolist(), mc)
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_seeds_are_taken_modulo_2_63_and_distinct_seeds_draw_differently(small):
    env, states = small
    one = states[:1]

    def value(seed):
        return tuple(horizon_cost(env, one, 2, samples=4, seed=seed, mc=True))

    seeds = [0, 1, 2, 3, 5, 2**62 + 1]
    values = [value(s) for s in seeds]
    assert len(set(values)) == len(seeds)  # every bit of the seed below 63 counts
    assert value(7 + 2**63) == value(7)  # and bit 63 does not (a seed is a 63-bit number)


def test_the_estimator_seeds_each_call_by_its_first_state(small):
    """Candidates of one decision share their draws (same first state, same values); another
    first state (another decision) draws afresh; a batch of one is fine."""
    env, (a, b, c) = small
    est = horizon_estimator(2, 3)
    assert est(env, [a, b])[0] == est(env, [a, c])[0] == est(env, [a])[0]
    firsts = {float(est(env, [s, b])[1]) for s in (a, c, env.sample_states(5)[4])}
    assert len(firsts) > 1


def test_the_estimator_is_exact_at_horizon_1_only(small):
    env, states = small
    one, two = horizon_estimator(1, 4), horizon_estimator(2, 4)
    assert one.exact is True and two.exact is False
    assert np.array_equal(one(env, states), anticipatory_cost(env, states))
    assert one(env, []).shape == (0,)  # an empty batch has no first state to seed by


def test_the_horizon_and_sample_ranges_are_inclusive_and_booleans_are_refused():
    from antplan.anticipation.horizon import MAX_HORIZON, MAX_SAMPLES, check_horizon
    from antplan.core.errors import AntplanError

    for h, m in [(1, 1), (MAX_HORIZON, MAX_SAMPLES)]:
        check_horizon(h, m)  # both ends of both ranges are allowed
    for h, m in [(2, True), (2, MAX_SAMPLES + 1), (2, 4.0), (2.0, 4), (MAX_HORIZON + 1, 4)]:
        with pytest.raises(AntplanError, match="expected"):
            check_horizon(h, m)


@pytest.mark.parametrize(("h", "mc"), [(1, False), (2, False), (2, True)])
def test_an_empty_batch_gives_no_values_at_every_horizon(small, h, mc):
    env, _ = small
    out = horizon_cost(env, [], h, samples=4, seed=0, mc=mc)
    assert out.shape == (0,) and out.dtype == np.float64
    assert horizon_estimator(h, 4)(env, []).shape == (0,)
