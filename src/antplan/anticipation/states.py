"""States that planning meets: the states to label when training on task sequences (issue 10).

The estimator is used by A.P. (Alg. 1) to rank the candidates G_tau of one decision, at states
that task sequences actually reach; uniformly random states (``env.sample_states``) are not
those. :func:`sequence_states` runs task sequences on an env with two policies, myopic and A.P.
with the exact V_AP (``oracle-ap``), and collects, in order, every state they visit (the start
state, then the end state of every task) and the alternate goal states G_tau of every decision
(the candidates the learned A.P. would score), without repeats, each as the next task meets it
(``env.settle``; the identity in the blockworld). Sequence ``k`` draws its start
state and tasks from a stream seeded by ``(env seed, k)`` and a tag of its own (disjoint from the
evaluation's streams), so the list is a fixed, deterministic stream per env: the first N states
do not depend on N, on the worker or on the order of the work. Only the protocol is used
(``env.random_state``, ``env.alternate_goal_states``, the policies of
:mod:`antplan.anticipation.planners`), so every domain gets it.
"""

from __future__ import annotations

import math

import numpy as np

from antplan.anticipation.cost import draw_tasks
from antplan.anticipation.planners import Anticipatory, exact_estimator
from antplan.core.domain import Env, State
from antplan.core.errors import AntplanError
from antplan.core.types import Planner

STATE_SOURCES = ("random", "sequences", "mixed")
"""Where the states to label come from: ``env.sample_states`` (the paper's uniformly random
states), :func:`sequence_states`, or half of each (:func:`states_to_label`)."""
SEQUENCE_LENGTH = 10
"""Tasks per sequence (the paper's evaluation length)."""
_TAG = 0x5E95
MAX_SEQUENCES_PER_STATE, MIN_SEQUENCES = 20, 100
"""Give up after ``20 N + 100`` sequences (an env with fewer distinct reachable states)."""


def sequence_streams(env: Env, k: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(start-state, task) generators of sequence ``k`` of ``env``."""
    ss = np.random.SeedSequence([int(env.seed), int(k), _TAG])
    a, b = ss.spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b)


def _run(
    env: Env, oracle: Anticipatory, myopic: bool, start: State, tasks: list, found: dict
) -> None:
    """Run myopic (``myopic``) or ``oracle`` along ``tasks`` from ``start``, adding every
    visited state and every decision's G_tau to ``found`` (an insertion-ordered set)."""
    state = start
    found.setdefault(state, None)
    for task in tasks:
        first, cands = oracle.candidates(env, state, task)
        for c in cands:
            found.setdefault(env.settle(c), None)  # as A.P. scores it
        state = env.settle(first.end_state if myopic else oracle(env, state, task).end_state)
        found.setdefault(state, None)


def sequence_states(
    env: Env, n: int, planner: Planner | None = None, length: int = SEQUENCE_LENGTH
) -> list[State]:
    """The first ``n`` distinct states met along task sequences of ``env`` (see the module doc).

    For sequence k = 0, 1, ...: myopic and then oracle-ap from the same start state over the
    same ``length`` tasks; each decision adds its G_tau (the myopic plan's candidates, which
    include the myopic end state) and the state the policy ends in. Raises AntplanError if the
    env does not yield ``n`` distinct states within ``20 n + 100`` sequences.
    """
    if n <= 0:
        return []
    oracle = Anticipatory(exact_estimator(planner), planner, name="oracle-ap", exact_ends=True)
    found: dict[State, None] = {}
    limit = MAX_SEQUENCES_PER_STATE * n + MIN_SEQUENCES
    k = 0
    while len(found) < n:
        if k == limit:
            raise AntplanError(
                f"environment {env.seed}: states: only {len(found)} distinct states along "
                f"{limit} task sequences, {n} requested"
            )
        r_state, r_tasks = sequence_streams(env, k)
        start = env.random_state(r_state)
        tasks = [env.tasks[int(i)][0] for i in draw_tasks(env, r_tasks, length)]
        for myopic in (True, False):
            _run(env, oracle, myopic, start, tasks, found)
        k += 1
    return list(found)[:n]


def states_to_label(
    env: Env, n: int, source: str = "random", planner: Planner | None = None
) -> list[State]:
    """``n`` states of ``env`` to label: ``random`` (``env.sample_states(n)``), ``sequences``
    (:func:`sequence_states`) or ``mixed`` (the first ceil(n/2) random states, then the first
    floor(n/2) sequence states)."""
    if source == "random":
        return env.sample_states(n)
    if source == "sequences":
        return sequence_states(env, n, planner)
    if source == "mixed":
        half = math.ceil(n / 2)
        return env.sample_states(half) + sequence_states(env, n - half, planner)
    raise AntplanError(f"state_source: expected one of {', '.join(STATE_SOURCES)}, got '{source}'")
