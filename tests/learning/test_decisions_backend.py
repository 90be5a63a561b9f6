"""Decision scores plan with the backend they were given (the exact V_AP included), and each
decision records the seed of the environment it was made in."""

import numpy as np

from antplan.domains.blockworld import generate
from antplan.learning import decisions as dq
from antplan.planning import get_planner
from planner_helpers import Counting, no_default_backend


def blocks_estimator(env, states):
    return np.array([float(sum(s.blocks)) for s in states])


def test_decision_scores_use_the_given_backend_only(monkeypatch):
    envs, backend = [generate(10000), generate(10001)], Counting()
    no_default_backend(monkeypatch)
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
