"""V_AP (paper Eq. 3) against independent planner calls: the batch path equals one solve per
(state, task), and the label is the probability-weighted sum of the per-task costs. The one
task draw equals the two draws it replaced."""

import numpy as np
import pytest

from antplan.anticipation.cost import (
    anticipatory_cost,
    draw_tasks,
    expected_cost,
    task_costs,
    task_probabilities,
)
from antplan.core.errors import AntplanError
from antplan.planning import Capability, PlanResult, Status, get_planner
from antplan.planning.simulate import validate
from markers import HAS_NATIVE, requires_native


def test_task_costs_equal_independent_solve_calls(envs):
    """The default path (native batch when built) against one python-planner solve per
    (state, task), each plan replayed in the simulator."""
    planner = get_planner("python")
    for env in envs[:2]:
        states = env.sample_states(2)
        costs = task_costs(env, states) if HAS_NATIVE else task_costs(env, states, planner)
        assert costs.shape == (2, len(env.tasks)) and costs.dtype == np.int64
        for i, s in enumerate(states):
            for j, (task, _) in enumerate(env.tasks):
                result = planner.solve(env, s, task.goal())
                assert result.cost == costs[i, j]
                assert validate(env, s, result.actions, task.goal()).cost == costs[i, j]


@requires_native
def test_python_loop_path_equals_native_batch(envs):
    env = envs[4]
    states = env.sample_states(2)
    assert np.array_equal(task_costs(env, states), task_costs(env, states, get_planner("python")))


@pytest.mark.fd
def test_python_costs_match_fast_downward_on_a_few_problems(env):
    fd, py = get_planner("fd"), get_planner("python")
    state = env.sample_states(1)[0]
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
    states = env.sample_states(3)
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


class _Matrix(_Table):
    """A planner with the cost-matrix capability: its batch answer, with one -1, is used."""

    capabilities = Capability.SOLVE | Capability.COST_MATRIX

    def cost_matrix(self, env, states, goals):
        out = np.full((len(states), len(goals)), 500, dtype=np.int64)
        out[1, 2] = -1
        return out


def test_unsolvable_raises(env):
    states = env.sample_states(2)
    with pytest.raises(AntplanError, match=r"environment 0: task '.+' is unsolvable from state 0"):
        task_costs(env, states, _Table(Status.UNSOLVABLE))
    with pytest.raises(AntplanError, match="returned timeout"):
        task_costs(env, states, _Table(Status.TIMEOUT))
    planner = _Matrix()
    with pytest.raises(AntplanError, match=r"task '.+' is unsolvable from state 1 \(1 unsolvable"):
        task_costs(env, states, planner)
    assert planner.calls == []  # the batch capability was used, no single solves


def test_draw_tasks_equals_the_draws_it_replaced():
    """``draw_tasks`` gives exactly the draws of preparation (``p=probs``) and of the
    evaluation's sequences (``p=probs / probs.sum()``), for 20-25 uniform tasks."""

    class _Env:
        seed = 0

        def __init__(self, n):
            self.tasks = tuple((f"t{i}", 1.0 / n) for i in range(n))

    for n in range(20, 26):
        env = _Env(n)
        probs = np.array([p for _, p in env.tasks], dtype=np.float64)
        assert np.array_equal(task_probabilities(env), probs)
        for seed in range(300):
            for size in (10, 200):
                got = draw_tasks(env, np.random.default_rng(seed), size)
                prep = np.random.default_rng(seed).choice(n, size=size, p=probs)
                evaluate = np.random.default_rng(seed).choice(n, size=size, p=probs / probs.sum())
                assert np.array_equal(got, prep) and np.array_equal(got, evaluate)


def test_draw_tasks_of_none_leaves_the_generator(env):
    rng = np.random.default_rng(5)
    before = rng.bit_generator.state
    assert len(draw_tasks(env, rng, 0)) == 0
    assert rng.bit_generator.state == before
