"""Alternate goal states (Alg. 1) of restaurant tasks against a brute-force enumeration."""

import itertools

import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.goals import alternate_goal_states as alg1
from antplan.domains.restaurant.goals import manipulated_objects, parse_goal
from antplan.domains.restaurant.planners.native import NativePlanner
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.planning.simulate import validate

OBJ, CON = m.OBJECT_INDEX, m.CONTAINER_INDEX


@pytest.fixture(scope="module")
def env():
    return generate(21)


def _carry(state, moves):
    """A plan carrying each ``(object, container)`` in turn, from wherever the robot is."""
    plan, here = [], m.PLACES[state.robot]
    where = list(state.where)
    for o, c in moves:
        src = m.CONTAINERS[where[OBJ[o]]]
        for a, b in ((here, src), (src, c)):
            if a != b:
                plan.append(("move", a, b))
            if b == src:
                plan.append(("pick", o, src))
        plan.append(("place", o, c))
        here, where[OBJ[o]] = c, CON[c]
    return plan


def _start(**where):
    spots = [CON["dishshelf"]] * m.N_OBJECTS
    for o, c in where.items():
        spots[OBJ[o]] = CON[c]
    return State(tuple(spots), m.START, -1, 1 << OBJ["mug1"], 0, 0, True)


def _brute_force(env, end, moving, task):
    """Every placement of ``moving`` onto containers that satisfies the task (robot aside)."""
    out = set()
    for spots in itertools.product(range(m.N_CONTAINERS), repeat=len(moving)):
        where = list(end.where)
        for o, c in zip(moving, spots, strict=True):
            where[o] = c
        cand = State(tuple(where), end.robot, -1, end.dirty, end.water, end.coffee, True)
        if env.satisfies(cand, task.goal()):
            out.add(tuple(where))
    return out


CASES = [
    ("place knife1 cutleryshelf", {"knife1": "countertop"}, [("knife1", "cutleryshelf")]),
    (
        "clear countertop",
        {"cup1": "countertop", "jar2": "countertop"},
        [("cup1", "cupshelf"), ("jar2", "servingtable1")],
    ),
    (
        "clear servingtable2",
        {"bread": "servingtable2", "apple": "servingtable2", "mug2": "servingtable2"},
        [("bread", "breadshelf"), ("apple", "countertop"), ("mug2", "dishwasher")],
    ),
    (
        "place bread breadshelf",
        {"bread": "servingtable3", "jar1": "breadshelf"},
        [("jar1", "cupshelf"), ("bread", "breadshelf")],
    ),
    # an object carried to container 0 (the fountain) is re-placed like any other
    ("clear countertop", {"cup1": "countertop"}, [("cup1", "fountain")]),
]


@pytest.mark.parametrize(("text", "where", "moves"), CASES)
def test_candidates_are_the_brute_force_set_with_the_end_first(env, text, where, moves):
    task = Task.parse(text)
    start = _start(**where)
    plan = _carry(start, moves)
    end = validate(env, start, plan, task.goal()).end
    moving = [OBJ[o] for o, _ in moves]
    assert manipulated_objects(plan) == moving
    cands = alg1(env, start, task, plan, end, 10**6)
    assert cands[0] == end and len(set(cands)) == len(cands)
    assert {c.where for c in cands} == _brute_force(env, end, moving, task)
    for cand in cands:
        env.check_state(cand)
        assert env.satisfies(cand, task.goal())
        same = [o for o in range(m.N_OBJECTS) if o not in moving]
        assert all(cand.where[o] == end.where[o] for o in same)
        assert (cand.dirty, cand.water, cand.coffee, cand.machine_water, cand.held) == (
            end.dirty,
            end.water,
            end.coffee,
            end.machine_water,
            -1,
        )
        if cand != end:  # the robot stands where the last object went
            assert cand.robot == cand.where[moving[-1]]


def test_the_cap_gives_a_deterministic_sample(env):
    text, where, moves = CASES[2]
    task, start = Task.parse(text), _start(**where)
    plan = _carry(start, moves)
    end = validate(env, start, plan, task.goal()).end
    full = alg1(env, start, task, plan, end, 10**6)
    assert len(full) == 12**3  # three objects, any container but the cleared table
    capped = alg1(env, start, task, plan, end, 25)
    assert len(capped) == 25 and capped[0] == end and len(set(capped)) == 25
    assert set(capped) <= set(full)
    assert alg1(env, start, task, plan, end, 25) == capped
    other = alg1(env, _start(**where, cup2="fountain"), task, plan, end, 25)
    assert other != capped  # the sample is seeded by the start state too
    assert alg1(env, start, task, plan, end, 1) == [end]


def test_a_plan_that_picks_nothing_has_only_its_end(env):
    start = State((CON["dishwasher"],) * m.N_OBJECTS, m.START, -1, 1 << OBJ["cup1"], 0, 0, False)
    plan = [("move", "start", "dishwasher"), ("wash", "cup1")]
    task = Task.parse("clean cup1")
    end = validate(env, start, plan, task.goal()).end
    assert alg1(env, start, task, plan, end, 50) == [end]


def test_manipulated_objects_are_ordered_by_their_last_place():
    plan = [
        ("pick", "cup1", "fountain"),
        ("place", "cup1", "countertop"),
        ("pick", "mug1", "countertop"),
        ("place", "mug1", "fountain"),
        ("pick", "cup1", "countertop"),
        ("place", "cup1", "dishwasher"),
        ("pick", "apple", "dishwasher"),
    ]
    assert manipulated_objects(plan) == [OBJ["mug1"], OBJ["cup1"], OBJ["apple"]]


def test_an_unknown_generator_is_refused_in_one_line(env):
    with pytest.raises(AntplanError, match="bogus") as e:
        env.alternate_goal_states(
            env.initial_state, env.tasks[0][0], [], env.initial_state, 5, generator="bogus"
        )
    assert "\n" not in str(e.value)


def test_the_env_leaves_out_candidates_that_make_a_new_pile(env):
    from antplan.domains.restaurant.world import RELOCATE_CAPACITY

    start = State(tuple([CON["dishshelf"]] * 4 + [CON["countertop"]] * 4 + [3, 4, 5, 6]))
    task = Task.parse("clear countertop")
    plan = NativePlanner().solve(env, start, task.goal()).actions
    end = validate(env, start, plan, task.goal()).end
    every = alg1(env, start, task, plan, end, 10**6)
    kept = env.alternate_goal_states(start, task, plan, end, 10**6)
    room = [max(RELOCATE_CAPACITY, end.where.count(c)) for c in range(m.N_CONTAINERS)]
    fits = [c for c in every[1:] if all(c.where.count(k) <= room[k] for k in range(13))]
    assert kept == [end, *fits] and len(fits) < len(every) - 1


def test_a_conflict_names_every_offending_object_in_a_list():
    """Two objects that cannot hold water: the conflict lists both, comma separated."""
    from antplan.core.types import Goal
    from antplan.domains.restaurant.goals import parse_goal

    spec = parse_goal(Goal((("has-water", "bowl1"), ("has-water", "knife1"), ("clean", "mug1"))))
    names = spec.conflict.removeprefix("goal: ").removesuffix(" cannot hold water")
    assert names.split(", ") == ["bowl1", "knife1"]  # m.OBJECTS order


# Edges: a pinned object wanted clear conflicts at every container; a capped G_tau repeats no end.


@pytest.mark.parametrize("container", m.CONTAINERS)
def test_at_and_clear_of_one_container_conflict_at_every_container(container):
    spec = parse_goal(Goal((("at", "cup1", container), ("clear", container))))
    assert spec.conflict == f"goal puts cup1 at {container} and wants it clear"
    for other in m.CONTAINERS:
        if other != container:
            assert parse_goal(Goal((("at", "cup1", container), ("clear", other)))).conflict == ""


def _clear_countertop(env):
    """cup1 carried from the countertop to the fountain: one moving object, 12 containers."""
    where = [CON["dishshelf"]] * m.N_OBJECTS
    where[OBJ["cup1"]] = CON["countertop"]
    start = State(tuple(where))
    plan = [
        ("move", m.PLACES[start.robot], "countertop"),
        ("pick", "cup1", "countertop"),
        ("move", "countertop", "fountain"),
        ("place", "cup1", "fountain"),
    ]
    task = Task.parse("clear countertop")
    return start, task, plan, validate(env, start, plan, task.goal()).end


def test_a_capped_sample_never_repeats_the_myopic_end():
    env = generate(21)
    start, task, plan, end = _clear_countertop(env)
    full = alg1(env, start, task, plan, end, 10**6)
    assert len(full) == m.N_CONTAINERS - 1  # brute force: any container but the countertop
    for limit in range(2, len(full)):  # every cap that samples
        capped = alg1(env, start, task, plan, end, limit)
        assert capped[0] == end and end not in capped[1:]
        assert len(capped) == limit and len(set(capped)) == limit
        assert set(capped) <= set(full)
