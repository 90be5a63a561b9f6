"""Pairing: every policy of an evaluation solves the same problems. Each policy's run equals an
independent replay of it alone (its start state and tasks from the sequence's streams, its
preparation from a fresh preparation stream), whichever policies run with it and in any order."""

import re
import zlib

import numpy as np
import pytest

from antplan.anticipation.planners import POLICY_NAMES, make_planner
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.experiments import evaluate as ev
from antplan.planning import get_planner


def hash_estimator(env, states):
    """Deterministic pseudo-random estimates in [0, 600) (a stand-in for a learned model)."""
    return np.array([600.0 * (zlib.crc32(repr(s).encode()) % 1000) / 1000 for s in states])


CFG = ev.ExperimentConfig(
    envs=(20000, 20001),
    sequences=2,
    length=3,
    policies=POLICY_NAMES,
    model="unused.pt",  # the policies are built here, with hash_estimator
    prep_iterations=20,
    backend="native",
)


def policies(names):
    backend = get_planner(CFG.backend)
    return {
        n: make_planner(n, hash_estimator, backend, prep_iterations=CFG.prep_iterations)
        for n in names
    }


def alone(env, name, sequence):
    """One policy replayed by hand: (start, tasks, preparation or None, decisions)."""
    policy = policies([name])[name]
    r_state, r_tasks, r_prep = ev.sequence_streams(CFG, env.seed, sequence)
    start = env.random_state(r_state)
    picks = r_tasks.choice(len(env.tasks), size=CFG.length, p=[p for _, p in env.tasks])
    tasks = [env.tasks[int(k)][0] for k in picks]
    state, prep = start, None
    if policy.prepare is not None:
        prep = policy.prepare(env, start, r_prep)
        state = prep.state
    decisions = []
    for task in tasks:
        d = policy(env, state, task)
        decisions.append(d)
        state = d.end_state
    return start, tasks, prep, decisions


def summary(start, tasks, prep, decisions):
    p = None if prep is None else (prep.state, prep.actions, prep.cost, prep.moves)
    return start, [str(t) for t in tasks], p, [(d.actions, d.cost, d.end_state) for d in decisions]


def as_summary(run: ev.SequenceRun):
    return summary(run.start, run.tasks, run.preparation, run.decisions)


@pytest.fixture(scope="module")
def env():
    return generate(CFG.envs[0])


@pytest.mark.parametrize("order", [POLICY_NAMES, POLICY_NAMES[::-1]], ids=["forward", "reverse"])
def test_every_policy_equals_its_replay_alone(env, order):
    for s in range(CFG.sequences):
        runs = ev.run_policies(CFG, env, s, policies(order))
        assert list(runs) == list(order)
        starts = {repr(r.start) for r in runs.values()}
        assert len(starts) == 1 and runs["myopic"].start.robot == env.start_place
        assert len({tuple(map(str, r.tasks)) for r in runs.values()}) == 1
        for name, run in runs.items():
            assert as_summary(run) == summary(*alone(env, name, s)), name
            one = ev.run_policies(CFG, env, s, policies([name]))[name]
            assert as_summary(one) == as_summary(run), name


def test_preparation_moves_so_the_preparation_stream_matters(env):
    """The pairing test above could fail: preparations here move, and on another preparation
    stream they end elsewhere."""
    start, *_ = alone(env, "prep-myopic", 0)
    _, _, r_prep = ev.sequence_streams(CFG, env.seed, 0)
    policy = policies(["prep-myopic", "oracle-prep"])
    fresh = [ev.sequence_streams(CFG, env.seed, 0)[2] for _ in policy]
    moved = [policy[n].prepare(env, start, r) for n, r in zip(policy, fresh, strict=True)]
    assert all(p.moves > 0 for p in moved)
    r_prep.random(5)  # a stream one policy has already drawn from
    other = policy["oracle-prep"].prepare(env, start, r_prep)
    assert (other.state, other.cost) != (moved[1].state, moved[1].cost)


def test_one_preparation_per_estimator_is_shared_and_timed(env):
    """prep-myopic and prep-ap prepare on the same estimator from the same stream: the
    preparation is made once and shared; oracle-prep (exact V_AP) makes its own. The recorded
    preparation time lies within the wall time of the whole sequence."""
    import time

    t0 = time.perf_counter()
    names = ["myopic", "prep-myopic", "ap", "prep-ap", "oracle-prep"]
    runs = ev.run_policies(CFG, env, 0, policies(names))
    wall = time.perf_counter() - t0
    for name in ("myopic", "ap"):  # no preparation, no preparation time
        run = runs.pop(name)
        assert run.preparation is None and run.prep_seconds == 0.0
    assert runs["prep-ap"].preparation is runs["prep-myopic"].preparation
    assert runs["oracle-prep"].preparation is not runs["prep-myopic"].preparation
    for run in runs.values():
        assert 0 < run.prep_seconds <= wall


class Lying:
    """Myopic, but reporting a wrong cost or a wrong end state."""

    def __init__(self, what):
        self.inner, self.what = make_planner("myopic", None, get_planner(CFG.backend)), what
        self.name, self.prepare = "liar", None

    def __call__(self, env, state, task):
        import dataclasses

        d = self.inner(env, state, task)
        if self.what == "cost":
            return dataclasses.replace(d, cost=d.cost + 1)
        return dataclasses.replace(d, end_state=state)


@pytest.mark.parametrize("what", ["cost", "end"])
def test_a_policy_that_misreports_its_plan_is_refused(env, what):
    start, tasks = ev.sequence_setup(CFG, env, 0)
    with pytest.raises(AntplanError, match=r"^environment 20000: policy liar reported cost"):
        ev.run_sequence(env, Lying(what), start, tasks, None)


class Failing:
    """A policy whose planner gives up on the third task."""

    name, prepare = "failing", None

    def __init__(self):
        self.calls = 0

    def __call__(self, env, state, task):
        self.calls += 1
        if self.calls == 3:
            raise AntplanError("native planner: memory limit (2048 MB) reached")
        return make_planner("myopic", None, get_planner(CFG.backend))(env, state, task)


def test_a_failing_decision_names_the_environment_policy_and_task(env):
    start, tasks = ev.sequence_setup(CFG, env, 0)
    want = (rf"^environment 20000: policy failing, task index 2 \({re.escape(str(tasks[2]))}\): "
            r"native planner: memory limit \(2048 MB\) reached$")  # fmt: skip
    with pytest.raises(AntplanError, match=want):
        ev.run_sequence(env, Failing(), start, tasks, None)


def test_a_failing_decision_in_an_evaluation_also_names_its_sequence(env):
    """What a re-run of one failing decision needs: map, sequence, policy and task."""
    tasks = ev.sequence_setup(CFG, env, 3)[1]
    task = re.escape(str(tasks[2]))
    want = rf"^environment 20000, sequence 3: policy failing, task index 2 \({task}\): "
    with pytest.raises(AntplanError, match=want):
        ev.run_policies(CFG, env, 3, {"failing": Failing()})


def test_decision_times_lie_within_the_wall_time(env):
    import time

    start, tasks = ev.sequence_setup(CFG, env, 0)
    t0 = time.perf_counter()
    run = ev.run_sequence(env, policies(["ap"])["ap"], start, tasks, None)
    wall = time.perf_counter() - t0
    assert len(run.seconds) == CFG.length and all(0 < s <= wall for s in run.seconds)
