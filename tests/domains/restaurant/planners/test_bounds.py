"""The restaurant native planner's oracle capabilities: ``lower_bounds`` (admissible, read by
the oracle's branch and bound on the exact V_AP) and ``plan_ends`` (the candidates' optimal
(cost, end state) in one call), and the oracle deciding with them exactly as without them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from antplan.anticipation import cost as cost_module
from antplan.anticipation.cost import draw_tasks
from antplan.anticipation.planners import Anticipatory, Myopic, _solve, exact_estimator
from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.planners.native import (
    NativePlanner,
    compile_goal,
    replay_steps,
    state_goal_args,
)
from antplan.domains.restaurant.state import State
from planner_helpers import Plain, walk

DOMAIN = get_domain("restaurant")
SEEDS = (20000, 20001)


class Bounded(Plain):
    """Only ``lower_bounds`` (the branch and bound without the batched candidate plans)."""

    def lower_bounds(self, env, states, goals):
        return self.inner.lower_bounds(env, states, goals)


@pytest.fixture(scope="module")
def native():
    return NativePlanner()


@pytest.fixture(scope="module")
def envs():
    return [DOMAIN.generate(seed, DOMAIN.default_config()) for seed in SEEDS]


def met_states(env, native, seed: int, n: int) -> list[State]:
    """Random start states, walked ones, and the alternate goal states of Alg. 1 (and wide:1)
    of random tasks from them, as planned and settled."""
    rng = np.random.default_rng(seed)
    ap = Anticipatory(exact_estimator(native), native, exact_ends=True)
    out: list[State] = []
    while len(out) < n:
        start = env.random_state(rng)
        out += [start, walk(env, start, rng, int(rng.integers(1, 10)))]
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        myopic, cands = ap.candidates(env, start, task)
        wide = env.alternate_goal_states(
            start, task, myopic.actions, myopic.end_state, 12, "wide:1"
        )
        for c in [*cands[:8], *wide[-4:]]:
            out += [c, env.settle(c)]
    return list(dict.fromkeys(out))[:n]


def test_lower_bounds_are_admissible(native, envs):
    pairs = positive = 0
    for env in envs:
        states = met_states(env, native, env.seed, 90)
        goals = [t.goal() for t, _ in env.tasks]
        lb = native.lower_bounds(env, states, goals)
        exact = native.cost_matrix(env, states, goals)
        assert lb.shape == exact.shape == (len(states), len(goals)) and lb.dtype == np.int64
        solved = exact >= 0
        assert (lb >= 0).all() and (lb[solved] <= exact[solved]).all()
        assert (lb[~solved] == 0).all()  # the dead-end rule (none expected here)
        for i in range(0, len(states), 17):  # the single-pair heuristic, clipped at 0
            for j in range(0, len(goals), 5):
                assert lb[i, j] == max(0, native.heuristic(env, states[i], goals[j]))
        pairs += int(solved.sum())
        positive += int((lb[solved] > 0).sum())
    assert pairs >= 300 and positive > 0.5 * pairs  # not vacuous


def test_a_detected_dead_end_bounds_at_zero(native, envs):
    env = envs[0]
    start = env.random_state(np.random.default_rng(3))
    served = dataclasses.replace(start, coffee=1 << m.OBJECT_INDEX["cup1"])  # never leaves
    goal = Goal((("empty", "cup1"),))
    assert native.heuristic(env, served, goal) == -1 and native.cost(env, served, goal) == -1
    lb = native.lower_bounds(env, [served, start], [goal, env.tasks[0][0].goal()])
    assert lb[0, 0] == 0 and lb[1, 0] == 0 and (lb >= 0).all()


def test_lower_bounds_shapes_and_bad_input(native, envs):
    env = envs[0]
    s = env.random_state(np.random.default_rng(4))
    goals = [t.goal() for t, _ in env.tasks[:3]]
    assert native.lower_bounds(env, [], goals).shape == (0, 3)
    out = native.lower_bounds(env, (s, s), [])
    assert out.shape == (2, 0) and out.dtype == np.int64
    bad_states = (
        State(s.where[:-1]),
        State(s.where, s.robot, 3),  # holds an object that has a place
        State(s.where, 99),
        s.where,
    )
    for bad in bad_states:
        with pytest.raises(AntplanError) as info:
            native.lower_bounds(env, [s, bad], goals)
        assert "\n" not in str(info.value)
    for bad_goal in ("serve-water cup1 servingtable1", Goal((("at", "cup9", "fountain"),))):
        with pytest.raises(AntplanError) as info:
            native.lower_bounds(env, [s], [bad_goal])
        assert "\n" not in str(info.value)


def _spec_args(env, target: State) -> tuple:
    """What :func:`compile_goal` passes the C++ side for ``env.state_goal(target)``."""
    spec = env.goal_spec(env.state_goal(target))
    at = np.full(m.N_OBJECTS, -1, dtype=np.int32)
    for o, c in spec.at:
        at[o] = c
    machine = -1 if spec.machine is None else int(spec.machine)
    flags = (spec.hand_free, spec.water, spec.coffee, spec.empty, spec.clean, spec.dirty)
    return (at, *flags, spec.clear, spec.sandwich, spec.fruit, machine)


def test_exact_goal_arguments_match_the_state_goal(native, envs):
    for env in envs:
        for target in met_states(env, native, env.seed + 5, 60):
            fast, ref = state_goal_args(target), _spec_args(env, target)
            assert np.array_equal(fast[0], ref[0]) and fast[1:] == ref[1:]
            compile_goal(env, env.state_goal(target))  # a valid goal


def test_plan_ends_are_the_solved_plans(native, envs):
    checked = unsolvable = 0
    for env in envs:
        rng = np.random.default_rng(env.seed + 9)
        for _ in range(4):
            start = walk(env, env.random_state(rng), rng, int(rng.integers(0, 6)))
            task = env.tasks[int(rng.integers(len(env.tasks)))][0]
            myopic = Myopic(native)(env, start, task)
            cands = env.alternate_goal_states(
                start, task, myopic.actions, myopic.end_state, 30, "wide:1"
            )
            targets = [*cands, *(walk(env, start, rng, k) for k in range(8)), env.settle(cands[0])]
            for target, (cost, end) in zip(
                targets, native.plan_ends(env, start, targets), strict=True
            ):
                try:
                    ref = _solve(native, env, start, env.state_goal(target), False)
                except AntplanError:  # unsolvable (a settled target: its coffee is gone)
                    assert (cost, end) == (-1, start)
                    unsolvable += 1
                    continue
                assert (cost, end) == (ref[0], ref[2])
                checked += 1
    assert checked >= 150 and unsolvable < checked
    s = envs[0].random_state(rng)
    assert native.plan_ends(envs[0], s, []) == []
    assert replay_steps(s, []) == s
    for bad in ((s.where, [s]), (s, [s.where]), (s, [State(s.where, 99)])):
        with pytest.raises(AntplanError):
            native.plan_ends(envs[0], *bad)
    scattered = dataclasses.replace(s, where=tuple((o * 5) % 13 for o in range(m.N_OBJECTS)))
    with pytest.raises(AntplanError, match=r"^native planner: time limit \(1e-09 s\) reached"):
        NativePlanner(time_limit=1e-9).plan_ends(envs[0], s, [scattered])


def _myopic_sequences(env, native, n_seq: int, length: int):
    """(state, task) of short sequences: random start, tasks from P(tau), myopic steps."""
    myopic = Myopic(native)
    for k in range(n_seq):
        rng = np.random.default_rng([env.seed, k])
        state = env.random_state(rng)
        for j in draw_tasks(env, rng, length):
            task = env.tasks[int(j)][0]
            yield state, task
            state = env.settle(myopic(env, state, task).end_state)


# (generator, weight, world, share): ``share`` bounds the exact V_AP rows each pruned oracle
# computes, as a share of the unpruned one's. Measured under half on the antplan-v1 maps; on
# the followup maps (smaller move costs) weight 5 with Alg. 1's candidates prunes less (437 of
# 2 x 403), so there the check is only that pruning saves rows.
PRUNED = [("alg1", 1.0, "followup", 0.5), ("followup:1", 1.0, "followup", 0.5),
          ("alg1", 5.0, "followup", 1.0), ("alg1", 5.0, "antplan-v1", 0.5)]  # fmt: skip


@pytest.mark.parametrize(("generator", "weight", "world", "share"), PRUNED)
def test_pruned_oracle_decides_as_the_unpruned_one(
    native, envs, generator, weight, world, share, monkeypatch
):
    def oracle(planner):
        est = exact_estimator(planner)
        kw = {"name": "oracle-ap", "exact_ends": True, "generator": generator, "weight": weight}
        return Anticipatory(est, planner, **kw)

    rows = {"fast": 0, "slow": 0}
    exact_costs = cost_module.task_costs

    def counted(env, states, planner=None):  # the exact V_AP rows computed
        rows[phase] += len(states)
        return exact_costs(env, states, planner)

    monkeypatch.setattr(cost_module, "task_costs", counted)
    fast, bounded, slow = oracle(native), oracle(Bounded(native)), oracle(Plain(native))
    decisions = candidates = 0
    if world != "followup":
        envs = [DOMAIN.generate(seed, DOMAIN.config_from_json({"world": world})) for seed in SEEDS]
    for env in envs:
        for state, task in _myopic_sequences(env, native, 2, 5):
            phase = "fast"
            a, b = fast(env, state, task), bounded(env, state, task)
            phase = "slow"
            c = slow(env, state, task)
            for d in (a, b):
                assert (d.end_state, d.actions, d.cost) == (c.end_state, c.actions, c.cost)
                assert d.stats == c.stats  # chosen and both estimates, bit for bit
            decisions += 1
            candidates += c.stats["candidates"]
    assert decisions == 20 and candidates > 3 * decisions
    assert rows["fast"] < 2 * share * rows["slow"]  # not vacuous: each pruned path saved rows


def test_learned_ap_costs_from_plan_ends_match_the_goal_costs(native, envs):
    inner = exact_estimator(native)

    def learned(env, states):  # not flagged exact: no pruning, scored at the candidates
        return inner(env, states)

    fast = Anticipatory(learned, native, generator="followup:1")
    slow = Anticipatory(learned, Plain(native), generator="followup:1")
    for state, task in _myopic_sequences(envs[1], native, 1, 4):
        a, b = fast(envs[1], state, task), slow(envs[1], state, task)
        assert (a.end_state, a.actions, a.cost, a.stats) == (
            b.end_state,
            b.actions,
            b.cost,
            b.stats,
        )


def test_batched_bounds_equal_one_heuristic_call_each(native, envs):
    """lower_bounds, end_bounds and target_bounds (one C++ call each) against the per-pair
    heuristic: max(h, 0), and for end_bounds the least over the robot at every place."""
    env = envs[1]
    states = met_states(env, native, 11, 24)
    goals = [t.goal() for t, _ in env.tasks]
    one = np.array([[max(native.heuristic(env, s, g), 0) for g in goals] for s in states])
    assert np.array_equal(native.lower_bounds(env, states, goals), one)
    free = [s for s in states if s.held == -1][:6]
    ends = native.end_bounds(env, free, goals)
    for row, t in zip(ends, free, strict=True):
        placed = [dataclasses.replace(env.settle(t), robot=p) for p in range(m.N_PLACES)]
        slow = [min(max(native.heuristic(env, s, g), 0) for s in placed) for g in goals]
        assert row.tolist() == slow
    start = states[0]
    slow = [max(native.heuristic(env, start, env.state_goal(t)), 0) for t in free]
    assert native.target_bounds(env, start, free).tolist() == slow
