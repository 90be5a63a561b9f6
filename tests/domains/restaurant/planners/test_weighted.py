"""The weighted A* backend (``weighted``): valid plans within weight x the optimum, the optimum
itself at weight 1, and its option checked."""

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.restaurant.planners.native import NativePlanner, WeightedNativePlanner
from antplan.planning import get_planner
from antplan.planning.simulate import validate

DOMAIN = get_domain("restaurant")


@pytest.fixture(scope="module")
def case():
    env = DOMAIN.generate(20005, DOMAIN.default_config())
    return env, env.sample_states(6), [t.goal() for t, _ in env.tasks]


@pytest.mark.parametrize("weight", [1.5, 2.0, 5.0])
def test_costs_lie_between_the_optimum_and_weight_times_it(case, weight):
    env, states, goals = case
    exact = NativePlanner().cost_matrix(env, states, goals)
    costs = WeightedNativePlanner(weight).cost_matrix(env, states, goals)
    solved = exact >= 0
    assert ((costs >= 0) == solved).all()
    assert (costs[solved] >= exact[solved]).all()
    assert (costs[solved] <= weight * exact[solved]).all()
    if weight >= 2:  # the weight makes some plans dearer: a search that is not A*
        assert (costs[solved] > exact[solved]).any()


def test_its_plans_replay_at_their_cost(case):
    env, states, goals = case
    planner = get_planner("weighted", domain="restaurant")
    for state in states[:2]:
        row = planner.solve_many(env, state, goals)
        for goal, cost in zip(goals, row, strict=True):
            r = planner.solve(env, state, goal)
            if cost < 0:
                assert not r.solved
                continue
            assert r.cost == cost
            assert validate(env, state, r.actions, goal).cost == cost


def test_weight_one_is_the_exact_search(case):
    env, states, goals = case
    assert np.array_equal(
        WeightedNativePlanner(1.0).cost_matrix(env, states, goals),
        NativePlanner().cost_matrix(env, states, goals),
    )


@pytest.mark.parametrize("bad", [0.5, 101, True, "2", float("nan")])
def test_a_bad_weight_is_refused(bad):
    with pytest.raises(AntplanError, match="native option 'weight': expected 1 to 100"):
        WeightedNativePlanner(bad)
