"""Sequence states follow the oracle-ap policy (scoring the end states its plans reach, not
the candidates), replayed with the public policies; ``mixed`` states plan with the backend
it was given."""

import pytest

from antplan.anticipation import states as st
from antplan.anticipation.cost import draw_tasks
from antplan.anticipation.planners import Anticipatory, exact_estimator, make_planner
from antplan.domains.blockworld import generate
from antplan.planning import get_planner
from planner_helpers import Counting, no_default_backend


def _replay(env, planner, oracle, n):
    """Sequence k: myopic, then ``oracle``, from the same start over the same tasks; every
    visited state and every decision's candidates, first occurrence first."""
    myopic, found, k = make_planner("myopic", planner=planner), {}, 0
    while len(found) < n:
        r_state, r_tasks = st.sequence_streams(env, k)
        start = env.random_state(r_state)
        tasks = [env.tasks[int(i)][0] for i in draw_tasks(env, r_tasks, st.SEQUENCE_LENGTH)]
        for policy in (myopic, oracle):
            state = start
            found.setdefault(state, None)
            for task in tasks:
                for c in oracle.candidates(env, state, task)[1]:
                    found.setdefault(env.settle(c), None)
                state = env.settle(policy(env, state, task).end_state)
                found.setdefault(state, None)
        k += 1
    return list(found)[:n]


def test_sequence_states_follow_the_oracle_that_scores_end_states():
    env, planner, n = generate(150), get_planner(), 40  # an env where the scoring matters
    want = _replay(env, planner, make_planner("oracle-ap", planner=planner), n)
    at_cands = Anticipatory(exact_estimator(planner), planner, name="oracle-ap")
    assert _replay(env, planner, at_cands, n) != want  # the test could fail
    assert st.sequence_states(env, n, planner) == want


def test_mixed_states_plan_with_the_given_backend(monkeypatch):
    env, backend = generate(4), Counting()
    want = env.sample_states(5) + st.sequence_states(env, 4, get_planner())
    no_default_backend(monkeypatch)
    got = st.states_to_label(env, 9, "mixed", backend)
    assert backend.calls >= 1 and got == want
    with pytest.raises(AssertionError, match="default backend"):  # the refusal is in force
        st.states_to_label(env, 9, "mixed")
