"""Edges of V_AP and the task draw that env JSON allows: probabilities that sum to 1 only
within the reader's tolerance are normalised before drawing, an env without a task
distribution is refused naming it, and an unsolvable task is named by its task string."""

import numpy as np
import pytest

from antplan.anticipation.cost import draw_tasks, task_costs, task_probabilities
from antplan.core.errors import AntplanError
from antplan.domains import env_from_json
from antplan.domains.blockworld import generate
from antplan.planning import Capability, PlanResult, Status


def _with_probabilities(seed, scale):
    data = generate(seed).to_json()
    for item in data["tasks"]:
        item["probability"] *= scale
    return env_from_json(data)


def test_draw_normalises_probabilities_that_sum_to_one_within_tolerance():
    env = _with_probabilities(4, 1 - 5e-7)  # accepted by the reader (|sum - 1| <= 1e-6)
    probs = task_probabilities(env)
    assert abs(probs.sum() - 1) > 1e-7
    got = draw_tasks(env, np.random.default_rng(9), 50)
    want = np.random.default_rng(9).choice(len(probs), size=50, p=probs / probs.sum())
    assert np.array_equal(got, want)


def test_an_env_without_tasks_is_refused_naming_it():
    data = generate(6).to_json()
    data["tasks"] = []
    env = env_from_json(data)
    for f in (task_probabilities, lambda e: task_costs(e, [e.initial_state])):
        with pytest.raises(AntplanError, match=r"^environment 6: has no task distribution$"):
            f(env)


class _Unsolvable:
    """A cost-matrix planner that cannot solve task 2 from state 1."""

    name = "table"
    capabilities = Capability.SOLVE | Capability.COST_MATRIX

    def solve(self, env, state, goal):
        return PlanResult(Status.SOLVED, 1)

    def cost_matrix(self, env, states, goals):
        out = np.full((len(states), len(goals)), 5, dtype=np.int64)
        out[1, 2] = -1
        return out


def test_an_unsolvable_task_is_named_by_its_task_string():
    env = generate(0)
    with pytest.raises(AntplanError) as err:
        task_costs(env, env.sample_states(2), _Unsolvable())
    assert f"task '{env.tasks[2][0]}' is unsolvable from state 1" in str(err.value)
