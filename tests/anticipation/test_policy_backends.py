"""Every policy plans (and prepares) with the backend it was given, not the domain default;
without one, the domain default gives the same decisions; myopic's stats say one candidate; a
task preparation cannot plan is named by its task string."""

import numpy as np
import pytest

from antplan.anticipation.planners import (
    POLICY_NAMES,
    exact_estimator,
    exact_goal_costs,
    make_planner,
)
from antplan.anticipation.prepare import prepare
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from planner_helpers import Counting, no_default_backend


def blocks_estimator(env, states):
    return np.array([float(sum(s.blocks)) for s in states])


@pytest.mark.parametrize("name", POLICY_NAMES)
def test_every_policy_uses_its_backend_and_the_default_agrees(name, monkeypatch):
    env = generate(1)
    rng = np.random.default_rng(4)
    starts = [env.random_state(rng) for _ in range(6)]
    task = env.tasks[1][0]
    backend = Counting()
    policy = make_planner(name, blocks_estimator, backend, prep_iterations=3)
    with monkeypatch.context() as m:
        no_default_backend(m)
        if policy.prepare is not None:
            policy.prepare(env, env.initial_state, np.random.default_rng(0))
            assert backend.calls >= 1
            backend.calls = 0
        ds = [policy(env, s, task) for s in starts]  # several starts: some with |G_tau| > 1
        d = policy(env, env.initial_state, task)
    assert backend.calls >= 1
    if name not in ("myopic", "prep-myopic"):
        counts = [x.stats["candidates"] for x in ds]
        assert min(counts) == 1 and max(counts) > 1  # both cases are checked below
    default = make_planner(name, blocks_estimator, prep_iterations=3)(env, env.initial_state, task)
    assert (default.cost, default.end_state) == (d.cost, d.end_state)
    if name == "myopic":
        assert d.stats == {"candidates": 1}
    for x in ds:  # a single candidate: nothing chosen, no estimate asked for
        if x.stats["candidates"] == 1 and name not in ("myopic", "prep-myopic"):
            assert x.stats == {"candidates": 1, "chosen": 0}


def test_a_task_preparation_cannot_plan_is_named():
    env = generate(1)
    task = env.tasks[0][0]
    backend = Counting(refuse=task.goal())
    rng = np.random.default_rng(0)
    with pytest.raises(AntplanError) as err:
        prepare(env, env.initial_state, blocks_estimator, 40, rng, planner=backend)
    assert f"environment 1: task '{task}' unsolvable while preparing" == str(err.value)


def test_goal_costs_and_exact_v_ap_use_the_given_backend():
    env = generate(1)
    backend = Counting()
    goals = [env.state_goal(s) for s in env.sample_states(2)]
    costs = exact_goal_costs(env, env.initial_state, goals, backend)
    assert backend.calls == 1 and list(costs) == list(
        exact_goal_costs(env, env.initial_state, goals)
    )
    v = exact_estimator(backend)(env, env.sample_states(2))
    assert backend.calls == 2 and list(v) == list(exact_estimator()(env, env.sample_states(2)))
