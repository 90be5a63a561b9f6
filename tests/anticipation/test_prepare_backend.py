"""Preparation plans with the backend its policy was given (not the domain default), and a task
it cannot plan is named by its task string."""

import numpy as np
import pytest

from antplan.anticipation.planners import make_planner
from antplan.anticipation.prepare import prepare
from antplan.core.errors import AntplanError
from antplan.core.types import PlanResult, Status
from antplan.domains.blockworld import generate
from antplan.planning import get_planner


class Counting:
    """A backend that counts its solve calls and passes them on (or refuses one task)."""

    def __init__(self, refuse=None):
        self.inner = get_planner("python")
        self.name, self.capabilities = "counting", self.inner.capabilities
        self.calls, self.refuse = 0, refuse

    def solve(self, env, state, goal):
        self.calls += 1
        if goal == self.refuse:
            return PlanResult(Status.UNSOLVABLE, None)
        return self.inner.solve(env, state, goal)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def blocks_estimator(env, states):
    return np.array([float(sum(s.blocks)) for s in states])


@pytest.mark.parametrize("name", ["prep-myopic", "prep-ap"])
def test_preparation_uses_the_policys_backend(name):
    env = generate(1)
    backend = Counting()
    policy = make_planner(name, blocks_estimator, backend, prep_iterations=3)
    policy.prepare(env, env.initial_state, np.random.default_rng(0))
    assert backend.calls >= 1


def test_a_task_preparation_cannot_plan_is_named():
    env = generate(1)
    task = env.tasks[0][0]
    backend = Counting(refuse=task.goal())
    rng = np.random.default_rng(0)
    with pytest.raises(AntplanError) as err:
        prepare(env, env.initial_state, blocks_estimator, 40, rng, planner=backend)
    assert f"environment 1: task '{task}' unsolvable while preparing" == str(err.value)
