"""V_AP weights every task by its own P(tau) (Eq. 3), on an env JSON whose distribution is far
from uniform (every generated one is uniform, where a plain mean gives the same number)."""

import numpy as np
import pytest

from antplan.anticipation.cost import anticipatory_cost, expected_cost, task_probabilities
from antplan.anticipation.planners import exact_estimator
from antplan.domains import env_from_json
from antplan.domains.blockworld import generate
from antplan.planning import get_planner


def skewed(seed: int):
    """The env of ``seed`` with P(tau) proportional to 1, 2, 4, ... (renormalised)."""
    data = generate(seed).to_json()
    weights = 2.0 ** np.arange(len(data["tasks"]))
    for item, w in zip(data["tasks"], weights / weights.sum(), strict=True):
        item["probability"] = float(w)
    return env_from_json(data)


def test_v_ap_is_the_probability_weighted_sum_of_independent_solves():
    env = skewed(3)
    probs = task_probabilities(env)
    assert probs.max() / probs.min() > 1000  # the case this test is about
    slow = get_planner("python")
    states = env.sample_states(3)
    costs = np.array(
        [[slow.solve(env, s, t.goal()).cost for t, _ in env.tasks] for s in states], dtype=float
    )
    want = [sum(p * c for (_, p), c in zip(env.tasks, row, strict=True)) for row in costs]
    assert not np.allclose(want, costs.mean(axis=1))  # a plain mean would be another number
    assert anticipatory_cost(env, states) == pytest.approx(want, rel=1e-12)
    assert anticipatory_cost(env, states, slow) == pytest.approx(want, rel=1e-12)
    assert exact_estimator()(env, states) == pytest.approx(want, rel=1e-12)
    assert expected_cost(env, costs) == pytest.approx(want, rel=1e-12)
