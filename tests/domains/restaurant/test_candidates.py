"""Restaurant candidate generators beyond Alg. 1: followup:K (the follow-up's family-specific
candidates) and wide:K."""

import numpy as np
import pytest

from antplan.anticipation.planners import candidate_generator
from antplan.core.candidates import GeneratorSpec
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.restaurant import goals
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.candidates import FOLLOWUP_CAP, goal_key, widen
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.domains.restaurant.world import RELOCATE_CAPACITY
from antplan.planning import get_planner
from antplan.planning.simulate import simulate

OBJ, CON = m.OBJECT_INDEX, m.CONTAINER_INDEX
GENERATORS = ("followup", "followup:2", "wide:1")


def _decision(env, state, task, planner):
    actions = [tuple(a) for a in planner.solve(env, state, task.goal()).actions]
    return actions, simulate(env, state, actions).end


@pytest.fixture(scope="module")
def decisions():
    """(env, state, task, plan, end) of every task from two random states of two envs."""
    planner = get_planner(domain="restaurant")
    out = []
    for seed in (3, 4):
        env = generate(seed)
        rng = np.random.default_rng(seed)
        for _ in range(2):
            state = env.random_state(rng)
            for task, _ in env.tasks:
                out.append((env, state, task, *_decision(env, state, task, planner)))
    return out


def _exact_goals(env, states):
    return [frozenset(env.state_goal(s).atoms) for s in states]


@pytest.mark.parametrize("generator", GENERATORS)
def test_every_candidate_satisfies_the_task_is_valid_and_distinct(decisions, generator):
    limit = 400 if generator.startswith("wide") else 5000
    grew = 0
    for env, state, task, plan, end in decisions:
        alg1 = env.alternate_goal_states(state, task, plan, end, limit)
        cands = env.alternate_goal_states(state, task, plan, end, limit, generator=generator)
        assert cands[0] == end and cands[: len(alg1)] == alg1 and len(cands) <= limit
        goals = _exact_goals(env, cands)
        assert len(set(goals)) == len(cands), (str(task), generator)
        for c in cands:
            env.check_state(c)
            assert env.satisfies(c, task.goal()) and c.held == -1
        if generator.startswith("followup"):
            assert len(cands) - len(alg1) <= FOLLOWUP_CAP
        grew += len(cands) > len(alg1)
    assert grew > len(decisions) // 3  # the generators do add candidates


def test_k0_is_alg1_and_spellings(decisions):
    env, state, task, plan, end = decisions[0]
    alg1 = env.alternate_goal_states(state, task, plan, end, 5000)
    for g in ("followup:0", "wide:0", "alg1"):
        assert env.alternate_goal_states(state, task, plan, end, 5000, generator=g) == alg1
    known = get_domain("restaurant").candidate_generators
    assert set(known) == {"alg1", "followup", "wide"}
    assert candidate_generator("restaurant", "FollowUp") == "followup:1"
    for bad in ("followup:9", "bogus", "alg1:1"):
        with pytest.raises(AntplanError, match=f"^candidate generator '{bad}': "):
            env.alternate_goal_states(state, task, plan, end, 5000, generator=bad)


def _start(**where):
    spots = [CON["dishshelf"]] * m.N_OBJECTS
    for o, c in where.items():
        spots[OBJ[o]] = CON[c]
    return State(tuple(spots), m.START, -1, 1 << OBJ["knife1"], 0, 0, False)


def test_a_serve_task_brings_a_filled_jar_to_every_container():
    env, planner = generate(5), get_planner(domain="restaurant")
    state = _start(cup1="cupshelf")
    task = Task.parse("serve-water cup1 servingtable1")
    plan, end = _decision(env, state, task, planner)
    cands = env.alternate_goal_states(state, task, plan, end, 5000, generator="followup")
    keys = {goal_key(c) for c in cands}
    for c in range(m.N_CONTAINERS):  # the edit written out by hand: jar at c, with water
        for j in ("jar1", "jar2"):
            where = list(end.where)
            where[OBJ[j]] = c
            want = State(tuple(where), c, -1, end.dirty, end.water | 1 << OBJ[j], end.coffee)
            crowded = where.count(c) > max(RELOCATE_CAPACITY, end.where.count(c))
            assert (goal_key(want) in keys) != crowded, (j, m.CONTAINERS[c])  # no new piles


def test_a_solid_task_relocates_and_washes_the_knife():
    env, planner = generate(5), get_planner(domain="restaurant")
    state = _start(bread="breadshelf", orangespread="spreadshelf", knife1="cutleryshelf")
    task = Task.parse("serve-sandwich servingtable2")
    plan, end = _decision(env, state, task, planner)
    assert end.dirty >> OBJ["knife1"] & 1  # the spread dirtied it
    cands = env.alternate_goal_states(state, task, plan, end, 5000, generator="followup")
    washed = [c for c in cands if not c.dirty >> OBJ["knife1"] & 1]
    pile = CON["dishshelf"]  # the other nine objects: no tenth there (RELOCATE_CAPACITY)
    assert end.where.count(pile) == 9 > RELOCATE_CAPACITY
    want = set(range(m.N_CONTAINERS)) - {pile}
    assert {c.where[OBJ["knife1"]] for c in washed} == want


def test_organising_tidies_the_robots_place():
    env, planner = generate(5), get_planner(domain="restaurant")
    state = _start(knife1="countertop", apple="cutleryshelf", bread="cutleryshelf")
    task = Task.parse("place knife1 cutleryshelf")
    plan, end = _decision(env, state, task, planner)
    assert end.robot == CON["cutleryshelf"]
    alg1 = env.alternate_goal_states(state, task, plan, end, 5000)
    cands = env.alternate_goal_states(state, task, plan, end, 5000, generator="followup")
    assert len(alg1) == 1  # the task pins the only object the plan carried
    moved = {
        (o, c.where[o]) for c in cands[1:] for o in range(m.N_OBJECTS) if c.where[o] != end.where[o]
    }
    assert moved == {
        (OBJ[o], c)
        for o in ("apple", "bread")
        for c in range(m.N_CONTAINERS)
        if c not in (CON["cutleryshelf"], CON["dishshelf"])  # no tenth object on the nine
    }


def test_the_cap_holds_and_sampling_is_deterministic():
    env, planner = generate(6), get_planner(domain="restaurant")
    state = _start(cup1="cupshelf", jar1="dishwasher")
    task = Task.parse("serve-water cup1 servingtable3")
    plan, end = _decision(env, state, task, planner)
    alg1 = env.alternate_goal_states(state, task, plan, end, 5000)
    # followup:2 pairs the two jars' 26 placements: more than the cap of 50
    a = env.alternate_goal_states(state, task, plan, end, 5000, generator="followup:2")
    b = generate(6).alternate_goal_states(state, task, plan, end, 5000, generator="followup:2")
    assert len(a) - len(alg1) == FOLLOWUP_CAP and a == b
    both = [
        c
        for c in a[len(alg1) :]
        if c.water & m.JARS == m.JARS and c.where[OBJ["jar1"]] != end.where[OBJ["jar1"]]
    ]
    assert both  # the sample reaches combined edits
    small = env.alternate_goal_states(state, task, plan, end, len(alg1) + 7, generator="wide:2")
    assert len(small) == len(alg1) + 7
    assert small == env.alternate_goal_states(
        state, task, plan, end, len(alg1) + 7, generator="wide:2"
    )


def test_a_cleaning_task_puts_the_washed_object_on_every_container():
    """The mug is clean already: an empty plan, Alg. 1 has only the end; the cleaning edits
    are the mug (washed) on every container that takes one more object."""
    env, planner = generate(5), get_planner(domain="restaurant")
    state = _start(mug1="countertop")
    task = Task.parse("clean mug1")
    plan, end = _decision(env, state, task, planner)
    assert plan == [] and env.alternate_goal_states(state, task, plan, end, 5000) == [end]
    cands = env.alternate_goal_states(state, task, plan, end, 5000, generator="followup")
    keys = {goal_key(c) for c in cands}
    for c in range(m.N_CONTAINERS):  # the edit written out by hand
        where = list(end.where)
        where[OBJ["mug1"]] = c
        want = State(tuple(where), c, -1, end.dirty & ~(1 << OBJ["mug1"]), end.water, end.coffee)
        crowded = where.count(c) > max(RELOCATE_CAPACITY, end.where.count(c))
        assert (goal_key(want) in keys) != crowded, m.CONTAINERS[c]
    assert len(cands) > 5


# Edges: a clear task drawing the room left among its follow-up edits; wide:K and the bread.


def test_a_crowded_clear_task_draws_the_room_left_sorted_and_seeded():
    env = generate(5)
    state = env.random_state(np.random.default_rng(5))
    task = Task.parse("clear servingtable3")
    cleared = [o for o in range(m.N_OBJECTS) if state.where[o] == CON["servingtable3"]]
    assert len(cleared) == 5  # 9^5 re-placements: far more than the room below
    plan, end = _decision(env, state, task, get_planner(domain="restaurant"))
    base = goals.alternate_goal_states(env, state, task, plan, end, 10)
    spec, manipulated = GeneratorSpec("followup", 1), goals.manipulated_objects(plan)
    got = widen(env, state, task, base, manipulated, spec, 14)
    assert got[:10] == base and len(got) == 14
    extras = got[10:]
    keys = [goal_key(c) for c in extras]
    assert keys == sorted(keys) and len(set(keys)) == 4  # drawn, then sorted
    assert not set(keys) & {goal_key(b) for b in base}
    for c in extras:
        env.check_state(c)
        assert env.satisfies(c, task.goal())
        changed = {o for o in range(m.N_OBJECTS) if c.where[o] != end.where[o]}
        assert changed <= set(cleared)
    assert widen(env, state, task, base, manipulated, spec, 14) == got  # same inputs, same list


def _moved_by_extras(env, state, task, generator):
    plan, end = _decision(env, state, task, get_planner(domain="restaurant"))
    alg1 = env.alternate_goal_states(state, task, plan, end, 5000)
    cands = env.alternate_goal_states(state, task, plan, end, 5000, generator=generator)
    assert len(cands) > len(alg1)
    base_where = {c.where[OBJ["bread"]] for c in alg1}
    return {c.where[OBJ["bread"]] for c in cands[len(alg1) :]} - base_where


@pytest.mark.parametrize(
    ("task", "moves_bread"),
    [("serve-water cup1 servingtable1", True), ("serve-sandwich servingtable1", False)],
)
def test_wide_moves_the_bread_unless_the_task_names_it(task, moves_bread):
    spots = [CON["dishshelf"]] * m.N_OBJECTS
    for o, c in {"cup1": "countertop", "bread": "breadshelf", "knife1": "cutleryshelf"}.items():
        spots[OBJ[o]] = CON[c]
    spots[OBJ["orangespread"]] = CON["spreadshelf"]
    state = State(tuple(spots), m.START, -1, 0, 0, 0, False)
    new_places = _moved_by_extras(generate(5), state, Task.parse(task), "wide:1")
    assert bool(new_places) == moves_bread
