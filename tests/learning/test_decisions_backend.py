"""Decision scores plan with the backend they were given (the exact V_AP included), and each
decision records the seed of the environment it was made in."""

import numpy as np

from antplan.domains.blockworld import generate
from antplan.learning import decisions as dq
from antplan.planning import get_planner


class Counting:
    """A backend that counts its calls and passes them on to the default."""

    def __init__(self):
        self.inner = get_planner()
        self.name, self.capabilities = "counting", self.inner.capabilities
        self.calls = 0

    def solve(self, env, state, goal):
        self.calls += 1
        return self.inner.solve(env, state, goal)

    def solve_many(self, env, state, goals):
        self.calls += 1
        return self.inner.solve_many(env, state, goals)

    def cost_matrix(self, env, states, goals):
        self.calls += 1
        return self.inner.cost_matrix(env, states, goals)


def blocks_estimator(env, states):
    return np.array([float(sum(s.blocks)) for s in states])


def test_decision_scores_use_the_given_backend_only(monkeypatch):
    import antplan.anticipation.planners as planners
    import antplan.planning as planning

    envs, backend = [generate(10000), generate(10001)], Counting()

    def refuse(*args, **kwargs):
        raise AssertionError("the domain default backend was used")

    monkeypatch.setattr(planners, "_domain_backend", refuse)
    monkeypatch.setattr(planning, "get_planner", refuse)
    scores, total = dq.decision_scores(blocks_estimator, envs, 2, 4, backend)
    assert backend.calls >= 1 and total == 2 * 2 * 4 and scores
    for d in scores:
        assert len(d.exact) == len(d.costs) == len(d.estimate) > 1


def test_each_decision_records_its_environment_seed():
    envs, planner = [generate(10000), generate(10001)], get_planner()
    scores, total = dq.decision_scores(blocks_estimator, envs, 2, 4, planner)
    seeds = [d.env for d in scores]
    assert set(seeds) == {10000, 10001} and seeds == sorted(seeds)  # env by env, in order
    assert dq.summarise_decisions(scores, total)["environments"] == 2
