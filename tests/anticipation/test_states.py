"""Sequence states (issue 10): the states task sequences meet, against a plain re-run."""

import math

import numpy as np
import pytest

from antplan.anticipation import states as st
from antplan.anticipation.cost import anticipatory_cost, draw_tasks
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.planning import get_planner
from antplan.planning.simulate import simulate


def _slow_sequence_states(env, planner, sequences):
    """Sequences 0..K-1 replayed with one ``solve`` per plan: every visited state and every
    candidate of both policies, first occurrence first."""
    found = []

    def add(s):
        if s not in found:
            found.append(s)

    def plan(state, goal):
        r = planner.solve(env, state, goal)
        actions = tuple(tuple(a) for a in r.actions)
        return r.cost, actions, simulate(env, state, actions).end

    for k in range(sequences):
        r_state, r_tasks = st.sequence_streams(env, k)
        start = env.random_state(r_state)
        tasks = [env.tasks[int(i)][0] for i in draw_tasks(env, r_tasks, st.SEQUENCE_LENGTH)]
        for oracle in (False, True):
            state = start
            add(state)
            for task in tasks:
                cost, actions, end = plan(state, task.goal())
                cands = env.alternate_goal_states(state, task, actions, end, 5000)
                for c in cands:
                    add(c)
                if oracle and len(cands) > 1:
                    ends = [(cost, end)] + [plan(state, env.state_goal(c))[::2] for c in cands[1:]]
                    v = anticipatory_cost(env, [e for _, e in ends], planner)
                    total = np.array([c for c, _ in ends]) + v
                    best = int(np.argmin(total))
                    end = ends[best if total[best] < total[0] else 0][1]
                add(end)
                state = end
    return found


def test_sequence_states_match_a_plain_replay_and_are_a_fixed_stream():
    env = generate(3)
    planner = get_planner()
    slow = _slow_sequence_states(env, planner, 2)
    fast = st.sequence_states(env, len(slow), planner)
    assert fast == slow
    assert len(set(fast)) == len(fast)
    assert st.sequence_states(env, 7, planner) == fast[:7]  # state i does not depend on N
    for s in fast:
        env.check_state(s)
    assert st.sequence_states(generate(4), 7, planner) != fast[:7]
    assert st.sequence_states(env, 0) == []


def test_mixed_is_half_random_then_half_sequences():
    env = generate(5)
    for n in (1, 6, 7):
        mixed = st.states_to_label(env, n, "mixed")
        half = math.ceil(n / 2)
        assert mixed == env.sample_states(half) + st.sequence_states(env, n - half)
        assert len(mixed) == n
    assert st.states_to_label(env, 5, "random") == env.sample_states(5)
    with pytest.raises(AntplanError, match="state_source"):
        st.states_to_label(env, 5, "everywhere")


def test_too_few_distinct_states_is_an_error(monkeypatch):
    monkeypatch.setattr(st, "MAX_SEQUENCES_PER_STATE", 0)
    monkeypatch.setattr(st, "MIN_SEQUENCES", 2)
    with pytest.raises(AntplanError, match=r"only \d+ distinct states along 2 task sequences"):
        st.sequence_states(generate(0), 10_000)
