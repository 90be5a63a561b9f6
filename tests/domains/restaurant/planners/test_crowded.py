"""The native planner on crowded states (issue 24): piles of up to 12 objects on one or two
containers, dirt, water, coffee, the tank and a held object, every task family and exact-state
goals, against exact searches that share no code with it: the Python reference with its
reductions (``ReferencePlanner(reduce=True)``), the cost of rearranging a single pile in
closed form, and (``-m slow``) Fast Downward. Every native plan is replayed in the simulator.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from antplan.core.types import Status
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.planners.native import NativePlanner
from antplan.domains.restaurant.planners.reference import ReferencePlanner
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.planning.fast_downward import FastDownward
from antplan.planning.simulate import validate
from planner_helpers import replayed_cost, walk

DOMAIN = get_domain("restaurant")
ENV = DOMAIN.generate(20005, DOMAIN.default_config())  # the map of issue 24's failures
NATIVE = NativePlanner()
REFERENCE = ReferencePlanner(max_nodes=40_000, reduce=True)
PORTFOLIO = "astar(max([lmcut(),ipdb()]))"


def native_cost(env, state: State, goal) -> int:
    """The native plan's cost (-1 unsolvable), after replaying it at that cost."""
    return replayed_cost(NATIVE, env, state, goal)


def reference_cost(env, state: State, goal) -> int:
    """The reduced reference's optimal cost (-1 unsolvable); it must finish."""
    r = REFERENCE.solve(env, state, goal)
    assert r.status in (Status.SOLVED, Status.UNSOLVABLE), (str(goal), state, r.stats)
    if r.solved:
        assert validate(env, state, r.actions, goal).cost == r.cost
    return r.cost if r.solved else -1


def pile(c: int, variant: int = 0) -> State:
    """All 12 objects on container ``c``, robot at the start: clean and dry (0), or every
    washable dirty with the tank full and the jars filled (1)."""
    where = (c,) * m.N_OBJECTS
    if variant == 0:
        return State(where, m.START)
    return State(where, m.START, -1, m.WASHABLE, m.JARS, 0, True)


def test_every_pile_clears_and_serves_as_the_reduced_reference_says():
    """Issue 24's reproduction (all 12 on servingtable2: clear it) and its siblings: each
    container holding all 12 objects, its clear task and a task that needs one of the pile."""
    tasks = {str(t): t for t, _ in ENV.tasks}
    checked = 0
    for c in range(m.N_CONTAINERS):
        name = m.CONTAINERS[c]
        goals = [tasks[f"clear {name}"]] if f"clear {name}" in tasks else []
        goals += [tasks["place knife1 cutleryshelf"], tasks["clean cup1"]]
        for task in goals:
            state = pile(c, checked % 2)
            assert native_cost(ENV, state, task.goal()) == reference_cost(ENV, state, task.goal())
            checked += 1
    assert checked == 32
    assert native_cost(ENV, pile(m.CONTAINER_INDEX["servingtable2"]), tasks[
        "clear servingtable2"].goal()) > 12 * 200  # fmt: skip


def single_pile_cost(env, state: State, target: State) -> int:
    """Rearranging a pile (every object that moves stands on one container X, the hand is
    free, nothing but positions changes) by carrying each object once from X to its target
    container and walking back, the farthest one last: an achievable cost."""
    moved = [o for o in range(m.N_OBJECTS) if state.where[o] != target.where[o]]
    (x,) = {state.where[o] for o in moved}
    d = env.move_cost
    back = [int(d[target.where[o], x]) for o in moved]
    carry = sum(m.PICK + m.PLACE + int(d[x, target.where[o]]) for o in moved)
    return int(d[state.robot, x]) + carry + sum(back) - max(back)


def test_a_pile_rearranges_at_the_cost_of_carrying_each_object_once():
    """The candidates of clearing a pile of 12 (Alg. 1's and the follow-up's re-placements:
    exact goals that move all 12 objects) cost exactly the direct plan of
    :func:`single_pile_cost`, which neither Fast Downward nor the reference finishes; on piles
    of 3 the reference confirms that this direct plan is optimal."""
    rng = np.random.default_rng(24)
    checked = small = 0
    for c in (m.COUNTERTOP, m.COFFEE_MACHINE, *m.TABLES):
        task = Task("clear", (m.CONTAINERS[c],))
        for k in (3, 12):
            where = [int(rng.integers(m.N_CONTAINERS)) for _ in range(m.N_OBJECTS)]
            for o in rng.choice(m.N_OBJECTS, k, replace=False):
                where[o] = c
            state = State(tuple(where), m.START)
            plan = NATIVE.solve(ENV, state, task.goal())
            end = ENV.plan_end(state, plan.actions)
            cands = ENV.alternate_goal_states(state, task, plan.actions, end, 500, "followup:1")
            for i in rng.choice(len(cands), min(6, len(cands)), replace=False):
                target, goal = cands[int(i)], ENV.state_goal(cands[int(i)])
                want = single_pile_cost(ENV, state, target)
                assert native_cost(ENV, state, goal) == want, (state, target)
                if k == 3 and small < 8:
                    assert reference_cost(ENV, state, goal) == want
                    small += 1
                checked += 1
    assert checked >= 50 and small == 8


# -- random crowded states (Hypothesis) --------------------------------------------------------
@st.composite
def crowded_states(draw) -> State:
    """6-12 objects on one container, the rest on a second one or anywhere; random dirt,
    water, coffee, tank, transients, a held object and the robot's place."""
    k = draw(st.integers(6, 12))
    first, second = draw(st.integers(0, 12)), draw(st.integers(0, 12))
    order = draw(st.permutations(range(m.N_OBJECTS)))
    rest = draw(st.lists(st.sampled_from([second, second, *range(13)]), min_size=12, max_size=12))
    where = [first if order.index(o) < k else rest[o] for o in range(m.N_OBJECTS)]
    dirty = draw(st.integers(0, 63))
    washable, fillable = m.bits(m.WASHABLE), m.bits(m.FILLABLE)
    dirty = sum(1 << o for i, o in enumerate(washable) if dirty >> i & 1)
    filled = draw(st.integers(0, 63))
    water = sum(1 << o for i, o in enumerate(fillable) if filled >> i & 1 and draw(st.booleans()))
    coffee = sum(1 << o for o in m.bits(m.DRINKWARE & ~water) if draw(st.integers(0, 4)) == 0)
    robot, held = draw(st.integers(0, m.N_PLACES - 1)), draw(st.integers(-1, m.N_OBJECTS - 1))
    if held >= 0 and draw(st.booleans()):
        where[held] = -1
        robot = robot if robot != m.START else where[(held + 1) % m.N_OBJECTS] % 13
    else:
        held = -1
    flags = draw(st.tuples(st.booleans(), st.booleans(), st.booleans()))
    return State(tuple(where), robot, held, dirty, water, coffee, *flags)


@st.composite
def goals(draw, state: State):
    """One of the 41 tasks, or the exact goal of a state a few random actions away."""
    if draw(st.booleans()):
        return ENV.tasks[draw(st.integers(0, len(ENV.tasks) - 1))][0].goal()
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return ENV.state_goal(walk(ENV, state, rng, draw(st.integers(1, 4))))


def _crowded_matches_reference(data) -> None:
    state = data.draw(crowded_states(), label="state")
    goal = data.draw(goals(state), label="goal")
    assert native_cost(ENV, state, goal) == reference_cost(ENV, state, goal)


def _fuzz(examples: int) -> settings:
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


@given(st.data())
@_fuzz(12)
def test_crowded_states_match_the_reduced_reference(data):
    _crowded_matches_reference(data)


@pytest.mark.slow
@given(st.data())
@_fuzz(400)
def test_crowded_states_match_the_reduced_reference_many(data):
    _crowded_matches_reference(data)


@pytest.mark.slow
@pytest.mark.fd
def test_crowded_states_match_fast_downward():
    """Piles of 5-8 objects, every task family and exact goals that move up to 5 objects of
    the pile, against Fast Downward (LM-cut+iPDB, 60 s; where it times out, the reference)."""
    rng = np.random.default_rng(2024)
    checked = fd = 0
    for trial in range(12):
        c = int(rng.integers(m.N_CONTAINERS))
        where = [int(rng.integers(m.N_CONTAINERS)) for _ in range(m.N_OBJECTS)]
        for o in rng.choice(m.N_OBJECTS, 5 + trial % 4, replace=False):
            where[o] = c
        state = State(tuple(where), int(rng.integers(m.N_CONTAINERS)), -1,
                      int(rng.integers(64)) & m.WASHABLE, 0, 0, bool(trial % 2))  # fmt: skip
        picks = [ENV.tasks[int(i)][0].goal() for i in rng.choice(len(ENV.tasks), 6, False)]
        moved = dataclasses.replace(state, where=tuple(
            (w + 1) % 13 if w == c and rng.random() < 0.5 else w for w in where))  # fmt: skip
        for goal in (*picks, ENV.state_goal(moved)):
            want = FastDownward(search=PORTFOLIO, time_limit=60).solve(ENV, state, goal)
            if want.status is Status.TIMEOUT:
                want_cost = reference_cost(ENV, state, goal)
            else:
                fd += 1
                want_cost = want.cost if want.solved else -1
            assert native_cost(ENV, state, goal) == want_cost, (str(goal), state)
            checked += 1
    assert checked == 84 and fd >= 60
