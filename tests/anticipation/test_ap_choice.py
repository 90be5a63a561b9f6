"""Alg. 1's choice in detail: the stats it records, an estimator of the wrong length or shape,
and a backend whose batch costs disagree with its plans (or cannot reach a candidate)."""

import numpy as np
import pytest

from antplan.anticipation.planners import Anticipatory, exact_goal_costs
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.planning import get_planner
from planner_helpers import BASIC


def multi_candidate_case():
    """(env, state, task, candidates) of a decision with several candidates."""
    env = generate(1)
    rng = np.random.default_rng(4)
    ap = Anticipatory(lambda e, s: np.zeros(len(s)), get_planner())
    while True:
        state = env.random_state(rng)
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        _, cands = ap.candidates(env, state, task)
        if len(cands) >= 3:
            return env, state, task, cands


def favour(target):
    """Estimates 0 for ``target``, 10^6 + i for the i-th other state (column vector shape)."""

    def est(env, states):
        return np.array([[0.0 if s == target else 1e6 + i] for i, s in enumerate(states)])

    return est


def test_stats_name_the_chosen_candidate_and_both_estimates():
    env, state, task, cands = multi_candidate_case()
    d = Anticipatory(favour(cands[2]), get_planner())(env, state, task)
    assert d.stats == {
        "candidates": len(cands),
        "chosen": 2,
        "estimate": 0.0,
        "myopic_estimate": 1e6,
    }
    assert d.end_state.blocks == cands[2].blocks


def test_an_estimator_of_the_wrong_length_is_refused():
    env, state, task, cands = multi_candidate_case()
    ap = Anticipatory(lambda e, s: np.zeros(len(s) - 1), get_planner())
    with pytest.raises(AntplanError) as err:
        ap(env, state, task)
    assert str(err.value) == f"estimator returned {len(cands) - 1} values for {len(cands)} states"


class Lying:
    """The default backend, but its batch costs are off by ``delta`` (or unsolvable: -1)."""

    def __init__(self, delta=None):
        self.inner, self.delta = get_planner(), delta
        self.name, self.capabilities = "lying", self.inner.capabilities & BASIC

    def solve(self, env, state, goal):
        return self.inner.solve(env, state, goal)

    def solve_many(self, env, state, goals):
        costs = np.asarray(self.inner.solve_many(env, state, goals))
        return np.full_like(costs, -1) if self.delta is None else costs + self.delta


def test_batch_costs_that_disagree_with_the_plan_are_refused():
    env, state, task, cands = multi_candidate_case()
    with pytest.raises(AntplanError, match=r"^environment 1: batch cost \d+ and planned cost \d+ "):
        Anticipatory(favour(cands[1]), Lying(-1))(env, state, task)


def test_an_unsolvable_candidate_is_refused_naming_the_environment():
    env, state, _, cands = multi_candidate_case()
    goals = [env.state_goal(c) for c in cands]
    with pytest.raises(AntplanError) as err:
        exact_goal_costs(env, state, goals, Lying())
    assert str(err.value) == "environment 1: an alternate goal state is unsolvable"
