"""V_AP (paper Eq. 3) against independent planner calls: the batch path equals one solve per
(state, task), and the label is the probability-weighted sum of the per-task costs."""

import numpy as np
import pytest

from antplan.anticipation import cost
from antplan.anticipation.cost import anticipatory_cost, expected_cost, task_costs
from antplan.core.errors import AntplanError
from antplan.experiments.datagen import sample_states
from antplan.planning import PlanResult, Status, get_planner
from antplan.planning.simulate import validate


def _has(module):
    try:
        __import__(module)
    except ImportError:
        return False
    return True


HAS_NATIVE = _has("antplan.domains.blockworld.planners.native")
HAS_PYTHON = _has("antplan.domains.blockworld.planners.macro")
needs_python = pytest.mark.skipif(not HAS_PYTHON, reason="python planner not available")
needs_native = pytest.mark.skipif(not HAS_NATIVE, reason="native planner not built")


@needs_python
def test_task_costs_equal_independent_solve_calls(envs):
    """The default path (native batch when built) against one python-planner solve per
    (state, task), each plan replayed in the simulator."""
    planner = get_planner("python")
    for env in envs[:2]:
        states = sample_states(env, 2)
        costs = task_costs(env, states) if HAS_NATIVE else task_costs(env, states, planner)
        assert costs.shape == (2, len(env.tasks)) and costs.dtype == np.int64
        for i, s in enumerate(states):
            for j, (task, _) in enumerate(env.tasks):
                result = planner.solve(env, s, task.goal())
                assert result.cost == costs[i, j]
                assert validate(env, s, result.actions, task.goal()).cost == costs[i, j]


@needs_native
@needs_python
def test_python_loop_path_equals_native_batch(envs):
    env = envs[4]
    states = sample_states(env, 2)
    assert np.array_equal(task_costs(env, states), task_costs(env, states, get_planner("python")))


@needs_python
def test_python_costs_match_fast_downward_on_a_few_problems(env):
    fd, py = get_planner("fd"), get_planner("python")
    state = sample_states(env, 1)[0]
    for task, _ in env.tasks[:3]:
        assert fd.solve(env, state, task.goal()).cost == py.solve(env, state, task.goal()).cost


class _Table:
    """A planner that answers from a cost table (and can refuse): tests the loop path alone."""

    name = "table"

    def __init__(self, status=Status.SOLVED):
        self.status, self.calls = status, []

    def solve(self, env, state, goal):
        self.calls.append((state, goal))
        c = 100 * (1 + sum(state.blocks)) + len(goal.atoms)
        return PlanResult(self.status, c if self.status is Status.SOLVED else None)


def test_loop_path_order_and_eq3(env):
    states = sample_states(env, 3)
    planner = _Table()
    costs = task_costs(env, states, planner)
    goals = [t.goal() for t, _ in env.tasks]
    assert planner.calls == [(s, g) for s in states for g in goals]
    for i, s in enumerate(states):
        for j, g in enumerate(goals):
            assert costs[i, j] == 100 * (1 + sum(s.blocks)) + len(g.atoms)
    v = anticipatory_cost(env, states, _Table())
    p = [prob for _, prob in env.tasks]
    want = [sum(pj * cj for pj, cj in zip(p, row, strict=True)) for row in costs.tolist()]
    assert v.dtype == np.float64 and v.shape == (3,)
    assert np.allclose(v, want, rtol=1e-12)
    assert np.allclose(v, costs.mean(axis=1))  # uniform P(tau)
    assert np.array_equal(expected_cost(env, costs), v)


def test_unsolvable_raises(env, monkeypatch):
    states = sample_states(env, 2)
    with pytest.raises(AntplanError, match="returned unsolvable"):
        task_costs(env, states, _Table(Status.UNSOLVABLE))

    def fake_matrix(env, states, goals, threads=1):
        out = np.full((len(states), len(goals)), 500, dtype=np.int64)
        out[1, 2] = -1
        return out

    monkeypatch.setattr(cost, "_native_cost_matrix", lambda: fake_matrix)
    with pytest.raises(AntplanError, match=r"unsolvable from state 1"):
        task_costs(env, states)
