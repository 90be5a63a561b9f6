"""The restaurant simulator: every action's preconditions and effects (the spec's table), goal
atoms, exact-state goals, states and their JSON and shard encodings, env JSON checks."""

import json
from dataclasses import replace

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal, InvalidAction
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.world import MAX_SAMPLE_STATES, Env

OBJ, CON = m.OBJECT_INDEX, m.CONTAINER_INDEX


@pytest.fixture(scope="module")
def env():
    return generate(11)


def make(
    where=None,
    robot="start",
    held=None,
    dirty=(),
    water=(),
    coffee=(),
    machine=False,
    sandwich=False,
    fruit=False,
):
    """A hand-built state: every object on the dishshelf unless ``where`` says otherwise."""
    spots = [CON["dishshelf"]] * m.N_OBJECTS
    for name, c in (where or {}).items():
        spots[OBJ[name]] = CON[c]
    if held is not None:
        spots[OBJ[held]] = -1

    def mask(names):
        return sum(1 << OBJ[n] for n in names)

    return State(
        tuple(spots),
        m.PLACE_INDEX[robot],
        -1 if held is None else OBJ[held],
        mask(dirty),
        mask(water),
        mask(coffee),
        machine,
        sandwich,
        fruit,
    )


def rich_state(rng) -> State:
    """Any valid state: objects anywhere, maybe one held, random masks and flags."""
    where = [int(c) for c in rng.integers(0, m.N_CONTAINERS, m.N_OBJECTS)]
    held = int(rng.integers(-1, m.N_OBJECTS))
    if held >= 0:
        where[held] = -1
    pick = [o for o in range(m.N_OBJECTS) if rng.random() < 0.4]
    dirty = sum(1 << o for o in pick) & m.WASHABLE
    water = sum(1 << o for o in range(m.N_OBJECTS) if rng.random() < 0.4) & m.FILLABLE
    coffee = sum(1 << o for o in range(m.N_OBJECTS) if rng.random() < 0.4) & m.DRINKWARE & ~water
    flags = [bool(rng.random() < 0.5) for _ in range(3)]
    return State(tuple(where), int(rng.integers(m.N_PLACES)), held, dirty, water, coffee, *flags)


def expect_invalid(env, cases):
    for state, action, why in cases:
        env.check_state(state)
        with pytest.raises(InvalidAction, match=why) as err:
            env.apply(state, action)
        assert "\n" not in str(err.value), action


# -- actions, one family at a time ------------------------------------------------------------
def test_move(env):
    s = make()
    t, cost = env.apply(s, ("move", "start", "fountain"))
    assert (
        t == replace(s, robot=CON["fountain"]) and cost == env.move_cost[m.START, CON["fountain"]]
    )
    t2, cost2 = env.apply(t, ("MOVE", "Fountain", "servingtable2"))
    assert t2.robot == CON["servingtable2"] and cost2 == env.move_cost[0, CON["servingtable2"]]
    expect_invalid(
        env,
        [
            (s, ("move", "fountain", "countertop"), "robot is at start, not fountain"),
            (t, ("move", "fountain", "start"), "never moves back"),
            (t, ("move", "fountain", "fountain"), "already at fountain"),
            (t, ("move", "fountain", "kitchen"), "unknown place 'kitchen'"),
            (t, ("move", "fountain"), "wrong arity"),
            (t, ("fly", "fountain", "countertop"), "unknown action"),
            (t, (), "empty action"),
        ],
    )


def test_pick_and_place(env):
    s = make({"mug1": "countertop"}, robot="countertop")
    t, cost = env.apply(s, ("pick", "mug1", "countertop"))
    assert cost == m.PICK and t.held == OBJ["mug1"] and t.where[OBJ["mug1"]] == -1
    assert t.where[:1] + t.where[2:] == s.where[:1] + s.where[2:]
    u, cost = env.apply(replace(t, robot=CON["servingtable1"]), ("place", "mug1", "servingtable1"))
    assert cost == m.PLACE and u.held == -1 and u.where[OBJ["mug1"]] == CON["servingtable1"]
    three = {"mug1": "countertop", "mug2": "countertop", "cup1": "countertop"}
    crowded = make(three, robot="countertop", held="cup2")
    v, _ = env.apply(crowded, ("place", "cup2", "countertop"))  # no capacity limit
    assert v.where.count(CON["countertop"]) == 4
    expect_invalid(
        env,
        [
            (t, ("pick", "mug2", "countertop"), "hand is not free"),
            (s, ("pick", "mug1", "fountain"), "robot is at countertop, not fountain"),
            (s, ("pick", "mug2", "countertop"), "mug2 is not at countertop"),
            (s, ("pick", "mug1", "start"), "unknown container 'start'"),
            (s, ("pick", "spoon", "countertop"), "unknown object 'spoon'"),
            (s, ("place", "mug1", "countertop"), "robot holds nothing, not mug1"),
            (t, ("place", "mug2", "countertop"), "robot holds mug1, not mug2"),
            (t, ("place", "mug1", "fountain"), "robot is at countertop, not fountain"),
        ],
    )


def test_fill_refill_drain_and_pour(env):
    at_fountain = make(robot="fountain", held="cup1")
    t, cost = env.apply(at_fountain, ("fill", "cup1"))
    assert cost == m.FILL and t.water == 1 << OBJ["cup1"]
    d, cost = env.apply(t, ("drain", "cup1"))
    assert cost == m.DRAIN and d == at_fountain
    jar = make({"jar1": "servingtable1"}, robot="servingtable1", held="cup2", water=["jar1"])
    r, cost = env.apply(jar, ("refill", "cup2", "jar1", "servingtable1"))
    assert cost == m.REFILL and r.water == (1 << OBJ["jar1"]) | (1 << OBJ["cup2"])  # jar keeps it
    pour = make(robot="coffeemachine", held="jar2", water=["jar2"])
    p, cost = env.apply(pour, ("pour", "jar2"))
    assert cost == m.POUR and p.water == 0 and p.machine_water
    expect_invalid(
        env,
        [
            (make(robot="countertop", held="cup1"), ("fill", "cup1"), "not fountain"),
            (make(robot="fountain", held="apple"), ("fill", "apple"), "apple cannot hold water"),
            (make(robot="fountain", held="cup1", dirty=["cup1"]), ("fill", "cup1"), "dirty"),
            (t, ("fill", "cup1"), "cup1 is not empty"),
            (make(robot="fountain", held="mug1", coffee=["mug1"]), ("fill", "mug1"), "not empty"),
            (make(robot="fountain"), ("fill", "cup1"), "robot holds nothing, not cup1"),
            (replace(jar, water=0), ("refill", "cup2", "jar1", "servingtable1"), "no water"),
            (jar, ("refill", "cup2", "jar2", "servingtable1"), "jar2 is not at servingtable1"),
            (jar, ("refill", "cup2", "cup1", "servingtable1"), "cup1 is not a jar"),
            (jar, ("refill", "cup2", "jar1", "dishshelf"), "jar1 is not at dishshelf"),
            (
                replace(jar, dirty=1 << OBJ["cup2"]),
                ("refill", "cup2", "jar1", "servingtable1"),
                "cup2 is dirty",
            ),
            (pour, ("pour", "jar1"), "robot holds jar2, not jar1"),
            (replace(pour, water=0), ("pour", "jar2"), "jar2 holds no water"),
            (replace(pour, robot=CON["fountain"]), ("pour", "jar2"), "not coffeemachine"),
            (at_fountain, ("drain", "cup1"), "cup1 holds no water"),
            (replace(t, robot=CON["dishwasher"]), ("drain", "cup1"), "not fountain"),
        ],
    )


def test_make_coffee(env):
    ready = make(
        {"mug2": "coffeemachine", "coffeegrinds": "coffeemachine"},
        robot="coffeemachine",
        machine=True,
    )
    t, cost = env.apply(ready, ("make-coffee", "mug2"))
    bit = 1 << OBJ["mug2"]
    assert cost == m.MAKE_COFFEE and (t.coffee, t.dirty, t.machine_water) == (bit, bit, False)
    held = make({"coffeegrinds": "coffeemachine"}, robot="coffeemachine", held="mug2", machine=True)
    jar = make(
        {"jar1": "coffeemachine", "coffeegrinds": "coffeemachine"},
        robot="coffeemachine",
        machine=True,
    )
    expect_invalid(
        env,
        [
            (jar, ("make-coffee", "jar1"), "jar1 is not a cup or mug"),
            (held, ("make-coffee", "mug2"), "mug2 is not at the coffeemachine"),
            (replace(ready, robot=CON["fountain"]), ("make-coffee", "mug2"), "not coffeemachine"),
            (replace(ready, machine_water=False), ("make-coffee", "mug2"), "has no water"),
            (
                make({"mug2": "coffeemachine"}, robot="coffeemachine", machine=True),
                ("make-coffee", "mug2"),
                "coffeegrinds is not at the coffeemachine",
            ),
            (replace(ready, dirty=bit), ("make-coffee", "mug2"), "mug2 is dirty"),
            (replace(ready, water=bit), ("make-coffee", "mug2"), "mug2 is not empty"),
        ],
    )


def test_wash(env):
    s = make({"bowl1": "dishwasher"}, robot="dishwasher", held="knife1", dirty=["bowl1"])
    t, cost = env.apply(s, ("wash", "bowl1"))  # the hand need not be free
    assert cost == m.WASH and t == replace(s, dirty=0)
    expect_invalid(
        env,
        [
            (t, ("wash", "bowl1"), "bowl1 is not dirty"),
            (make(robot="dishwasher", dirty=["cup1"]), ("wash", "cup1"), "not at the dishwasher"),
            (replace(s, robot=CON["fountain"]), ("wash", "bowl1"), "not dishwasher"),
            (s, ("wash", "apple"), "apple is not dirty"),
        ],
    )


def test_apply_spread(env):
    s = make(
        {"bread": "countertop", "orangespread": "countertop"}, robot="countertop", held="knife1"
    )
    action = ("apply-spread", "bread", "orangespread", "knife1")
    all_on_top = s.where[: OBJ["knife1"]] + (CON["countertop"],) + s.where[OBJ["knife1"] + 1 :]
    t, cost = env.apply(s, action)
    assert cost == m.APPLY_SPREAD and t.sandwich and t.dirty == 1 << OBJ["knife1"]
    expect_invalid(
        env,
        [
            (s, ("apply-spread", "apple", "orangespread", "knife1"), "expected bread"),
            (replace(s, robot=CON["fountain"]), action, "not countertop"),
            (
                make({"orangespread": "countertop"}, robot="countertop", held="knife1"),
                action,
                "bread is not at the countertop",
            ),
            (replace(s, held=-1, where=all_on_top), action, "robot holds nothing, not knife1"),
            (replace(s, dirty=1 << OBJ["knife1"]), action, "knife1 is dirty"),
            (replace(s, sandwich=True), action, "already applied"),
        ],
    )


def test_make_fruit_bowl(env):
    s = make({"apple": "countertop", "bowl1": "countertop"}, robot="countertop", held="knife1")
    action = ("make-fruit-bowl", "apple", "bowl1", "knife1")
    t, cost = env.apply(s, action)
    assert cost == m.MAKE_FRUIT_BOWL and t.fruit
    assert t.dirty == (1 << OBJ["knife1"]) | (1 << OBJ["bowl1"])
    expect_invalid(
        env,
        [
            (s, ("make-fruit-bowl", "bread", "bowl1", "knife1"), "expected apple"),
            (replace(s, dirty=1 << OBJ["bowl1"]), action, "bowl1 is dirty"),
            (replace(s, dirty=1 << OBJ["knife1"]), action, "knife1 is dirty"),
            (make({"bowl1": "countertop"}, robot="countertop", held="knife1"), action, "apple"),
            (replace(s, robot=CON["dishwasher"]), action, "not countertop"),
        ],
    )


# -- ground and applicable actions ------------------------------------------------------------
def test_ground_actions_are_well_typed_and_ordered(env):
    ground = env.ground_actions()
    assert len(ground) == len(set(ground))
    verbs = [a[0] for a in ground]
    order = ["move", "pick", "place", "fill", "refill", "pour", "drain", "make-coffee", "wash"]
    order += ["apply-spread", "make-fruit-bowl"]
    assert list(dict.fromkeys(verbs)) == order
    moves = [a for a in ground if a[0] == "move"]
    assert len(moves) == m.N_PLACES * m.N_CONTAINERS - m.N_CONTAINERS
    assert moves == sorted(moves, key=lambda a: (m.PLACE_INDEX[a[1]], m.PLACE_INDEX[a[2]]))
    assert verbs.count("pick") == verbs.count("place") == m.N_OBJECTS * m.N_CONTAINERS
    assert verbs.count("fill") == 6 and verbs.count("make-coffee") == 4
    assert verbs.count("refill") == (6 * 2 - 2) * m.N_CONTAINERS
    assert verbs.count("wash") == 6


def test_applicable_actions_are_exactly_the_ones_apply_accepts(env):
    rng = np.random.default_rng(3)
    ground = env.ground_actions()
    states = [env.initial_state, *env.sample_states(5), *(rich_state(rng) for _ in range(150))]
    top = dict.fromkeys(("bread", "orangespread", "apple", "bowl1"), "countertop")
    machine = dict.fromkeys(("mug1", "cup2", "coffeegrinds", "jar1"), "coffeemachine")
    states += [
        make(top, robot="countertop", held="knife1"),
        make(machine, robot="coffeemachine", held="cup1", machine=True, water=["jar1"]),
        make(robot="coffeemachine", held="jar2", water=["jar2"]),
    ]
    seen = set()
    for state in states:
        env.check_state(state)
        want = []
        for action in ground:
            try:
                env.apply(state, action)
            except InvalidAction:
                continue
            want.append(action)
        assert env.applicable_actions(state) == want, state
        seen |= {a[0] for a in want}
    assert seen == {a[0] for a in ground}  # every verb was exercised


def _walk(env, state, rng, steps):
    """A random walk preferring non-move actions; ``(plan, states, costs)``."""
    plan, states, costs = [], [state], []
    for _ in range(steps):
        actions = env.applicable_actions(state)
        other = [a for a in actions if a[0] != "move"]
        pool = other if other and rng.random() < 0.7 else actions
        action = pool[int(rng.integers(len(pool)))]
        state, cost = env.apply(state, action)
        plan.append(action)
        states.append(state)
        costs.append(cost)
    return plan, states, costs


def test_plan_end_and_waypoints_follow_apply(env):
    rng = np.random.default_rng(8)
    for start in [env.initial_state, *env.sample_states(4), rich_state(rng)]:
        plan, states, costs = _walk(env, start, rng, 60)
        assert env.plan_end(start, plan) == states[-1]
        points = env.waypoints(start, plan)
        places = [i + 1 for i, a in enumerate(plan) if a[0] == "place"]
        assert [w.n_actions for w in points] == places
        for w in points:
            assert w.state == states[w.n_actions] and w.state.held == -1
            assert w.cost == sum(costs[: w.n_actions])
    with pytest.raises(InvalidAction):
        env.plan_end(env.initial_state, [("jump",)])


# -- goals ------------------------------------------------------------------------------------
def test_satisfies_every_atom_kind(env):
    s = make(
        {"cup1": "servingtable1", "bread": "countertop"},
        robot="countertop",
        dirty=["mug1"],
        water=["cup1"],
        coffee=["mug2"],
        machine=True,
        sandwich=True,
        fruit=True,
    )
    holds = [
        ("hand-free",),
        ("at", "cup1", "servingtable1"),
        ("has-water", "cup1"),
        ("has-coffee", "mug2"),
        ("empty", "cup2"),
        ("empty", "apple"),
        ("clean", "cup1"),
        ("clean", "apple"),
        ("dirty", "mug1"),
        ("spread-applied", "bread"),
        ("in-bowl", "apple", "bowl1"),
        ("clear", "fountain"),
        ("machine-water",),
    ]
    fails = [
        ("at", "cup1", "servingtable2"),
        ("has-water", "cup2"),
        ("has-coffee", "mug1"),
        ("empty", "cup1"),
        ("empty", "mug2"),
        ("clean", "mug1"),
        ("dirty", "cup1"),
        ("clear", "servingtable1"),
        ("machine-dry",),
    ]
    for atom in holds:
        assert env.satisfies(s, Goal((atom,))), atom
    assert env.satisfies(s, Goal(tuple(holds)))
    for atom in fails:
        assert not env.satisfies(s, Goal((atom,))), atom
        assert not env.satisfies(s, Goal((*holds, atom))), atom
    bare = make(held="cup2")
    for atom in [("hand-free",), ("spread-applied", "bread"), ("in-bowl", "apple", "bowl1")]:
        assert not env.satisfies(bare, Goal((atom,))), atom
    assert env.satisfies(bare, Goal((("machine-dry",), ("clear", "servingtable3"))))


@pytest.mark.parametrize(
    ("atom", "why"),
    [
        (("on", "cup1", "fountain"), "not a restaurant goal atom"),
        (("at", "cup1"), "not a restaurant goal atom"),
        (("hand-free", "cup1"), "not a restaurant goal atom"),
        (("spread-applied", "apple"), "not a restaurant goal atom"),
        (("at", "spoon", "fountain"), "unknown object 'spoon'"),
        (("at", "cup1", "start"), "unknown container 'start'"),
        (("clear", "kitchen"), "unknown container 'kitchen'"),
    ],
)
def test_unknown_atoms_and_names_raise(env, atom, why):
    with pytest.raises(AntplanError, match=why):
        env.satisfies(env.initial_state, Goal((atom,)))
    with pytest.raises(AntplanError, match=why):
        env.check_goal(Goal((atom,)))


@pytest.mark.parametrize(
    "atoms",
    [
        [("at", "cup1", "fountain"), ("at", "cup1", "countertop")],
        [("at", "cup1", "fountain"), ("clear", "fountain")],
        [("has-water", "cup1"), ("has-coffee", "cup1")],
        [("has-water", "cup1"), ("empty", "cup1")],
        [("clean", "mug1"), ("dirty", "mug1")],
        [("has-water", "apple")],
        [("has-coffee", "jar1")],
        [("dirty", "bread")],
        [("machine-water",), ("machine-dry",)],
    ],
)
def test_contradictory_goals_are_refused_and_never_satisfied(env, atoms):
    goal = Goal(tuple(atoms))
    with pytest.raises(AntplanError):
        env.check_goal(goal)
    rng = np.random.default_rng(0)
    assert not any(env.satisfies(rich_state(rng), goal) for _ in range(50))


def _one_fact_changes(state):
    """Valid states that differ from ``state`` (hand free) in exactly one goal fact."""
    out = []
    for o in range(m.N_OBJECTS):
        for c in (0, m.N_CONTAINERS - 1):
            if c != state.where[o]:
                out.append(replace(state, where=state.where[:o] + (c,) + state.where[o + 1 :]))
        out.append(replace(state, where=state.where[:o] + (-1,) + state.where[o + 1 :], held=o))
    for o in m.bits(m.WASHABLE):
        out.append(replace(state, dirty=state.dirty ^ 1 << o))
    for o in m.bits(m.FILLABLE):
        if not state.coffee >> o & 1:
            out.append(replace(state, water=state.water ^ 1 << o))
    for o in m.bits(m.DRINKWARE):
        if not state.water >> o & 1:
            out.append(replace(state, coffee=state.coffee ^ 1 << o))
    out.append(replace(state, machine_water=not state.machine_water))
    return out


def test_state_goal_pins_every_fact_but_the_robot_and_absent_transients(env):
    rng = np.random.default_rng(5)
    states = [env.initial_state, *env.sample_states(3)]
    for _ in range(5):
        s = rich_state(rng)
        states.append(replace(s, held=-1, where=tuple(c if c >= 0 else 0 for c in s.where)))
    for state in states:
        goal = env.state_goal(state)
        env.check_goal(goal)
        assert env.satisfies(state, goal)
        for other in _one_fact_changes(state):
            env.check_state(other)
            assert not env.satisfies(other, goal), (state, other)
        moved = replace(state, robot=(state.robot + 1) % m.N_PLACES)
        served = replace(state, sandwich=True, fruit=True)
        assert env.satisfies(moved, goal) and env.satisfies(served, goal)
        for flag in ("sandwich", "fruit"):  # a served product is pinned (the task needs it)
            made = replace(state, **{flag: True})
            assert not env.satisfies(replace(made, **{flag: False}), env.state_goal(made))
    held = make(held="mug1", water=["mug1"])
    goal = env.state_goal(held)
    assert ("hand-free",) not in goal.atoms and env.satisfies(held, goal)


# -- states -----------------------------------------------------------------------------------
def test_random_state_follows_the_follow_ups_scheme(env):
    rng = np.random.default_rng(1)
    draws = [env.random_state(rng) for _ in range(400)]
    dirty = np.zeros(m.N_OBJECTS)
    for s in draws:
        env.check_state(s)
        assert s.robot == m.START and s.held == -1 and not (s.water or s.coffee)
        assert not (s.sandwich or s.fruit) and CON["fountain"] not in s.where
        assert s.dirty & ~m.WASHABLE == 0
        for c in range(m.N_CONTAINERS - 1):
            assert s.where.count(c) <= 2
        dirty += [s.dirty >> o & 1 for o in range(m.N_OBJECTS)]
    for o in m.bits(m.WASHABLE):
        assert 0.4 < dirty[o] / len(draws) < 0.6
    assert 0.4 < np.mean([s.machine_water for s in draws]) < 0.6
    # the last table takes the rest: sometimes more than two
    assert any(s.where.count(m.N_CONTAINERS - 1) > 2 for s in draws)
    assert len({s.where for s in draws}) == len(draws)


def test_random_state_honours_the_config():
    env = generate(2, RestaurantConfig(max_objects=0, p_dirty=1.0, p_machine_water=0.0))
    s = env.random_state(np.random.default_rng(0))
    # the last table takes everything, up to RELOCATE_CAPACITY; the rest spread evenly
    from antplan.domains.restaurant.world import RELOCATE_CAPACITY

    assert s.where.count(CON["servingtable3"]) == RELOCATE_CAPACITY
    others = [s.where.count(c) for c in range(m.N_CONTAINERS) if c not in (0, CON["servingtable3"])]
    assert max(others) - min(others) <= 1 and sum(others) == m.N_OBJECTS - RELOCATE_CAPACITY
    assert s.dirty == m.WASHABLE and not s.machine_water


def test_sample_states_depend_on_seed_and_index_only(env):
    many = env.sample_states(50)
    assert env.sample_states(7) == many[:7] and env.sample_states(0) == []
    assert generate(12).sample_states(7) != many[:7]
    for s in many:
        env.check_state(s)
        assert 0 <= s.robot < m.N_CONTAINERS and s.held == -1
        assert not (s.water & ~m.JARS or s.coffee or s.sandwich or s.fruit)
    assert len({s.robot for s in many}) > 5 and len({s.where for s in many}) == 50
    # each jar holds water in about half the states (P_JAR_WATER), independently
    share = [sum(bool(s.water >> j & 1) for s in many) / len(many) for j in m.bits(m.JARS)]
    assert all(0.3 < x < 0.7 for x in share) and len({s.water for s in many}) == 4
    with pytest.raises(AntplanError, match="states: expected 0 to"):
        env.sample_states(MAX_SAMPLE_STATES + 1)


def test_state_json_round_trips(env):
    rng = np.random.default_rng(2)
    for state in [env.initial_state, *(rich_state(rng) for _ in range(40))]:
        data = json.loads(json.dumps(env.state_to_json(state)))
        assert data["schema"] == "antplan.restaurant.state"
        assert set(data["where"]) == set(m.OBJECTS)
        assert env.state_from_json(data) == state


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.__setitem__("schema", "antplan.blockworld.state"), "field 'schema'"),
        (lambda d: d["where"].pop("mug1"), "field 'where': must name every object"),
        (lambda d: d["where"].__setitem__("mug1", "start"), "field 'where.mug1'"),
        (lambda d: d["where"].__setitem__("mug1", 3), "field 'where.mug1'"),
        (lambda d: d.__setitem__("robot", "kitchen"), "field 'robot'"),
        (lambda d: d.__setitem__("held", "spoon"), "field 'held'"),
        (lambda d: d.__setitem__("held", "mug1"), "held"),
        (lambda d: d.__setitem__("dirty", ["apple"]), r"field 'dirty\[0\]'"),
        (lambda d: d.__setitem__("water", ["bowl1"]), r"field 'water\[0\]'"),
        (lambda d: d.__setitem__("coffee", ["jar1"]), r"field 'coffee\[0\]'"),
        (lambda d: d.__setitem__("coffee", "mug1"), "field 'coffee'"),
        (lambda d: d.__setitem__("machine_water", 1), "field 'machine_water'"),
        (lambda d: d.pop("machine_water"), "field 'machine_water' is missing"),
        (lambda d: d.update(water=["mug1"], coffee=["mug1"]), "holds both"),
        (lambda d: d.update(tank=True), "field 'tank': unknown"),
    ],
)
def test_malformed_states_name_the_field(env, edit, field):
    data = env.state_to_json(env.initial_state)
    edit(data)
    with pytest.raises(AntplanError, match=field) as err:
        env.state_from_json(data)
    assert "\n" not in str(err.value)


def test_check_state_refuses_wrong_types(env):
    s = env.initial_state
    for bad in [
        "state",
        replace(s, where=list(s.where)),
        replace(s, robot=True),
        replace(s, robot=99),
        replace(s, dirty=1.0),
        replace(s, machine_water=1),
        replace(s, where=s.where[:-1]),
        replace(s, held=3),
    ]:
        with pytest.raises(AntplanError, match="state"):
            env.check_state(bad)


def test_shard_columns_round_trip(env):
    rng = np.random.default_rng(4)
    states = [env.initial_state, *env.sample_states(3), *(rich_state(rng) for _ in range(60))]
    cols = env.encode_states(states)
    assert {c.name for c in env.state_columns()} == set(cols)
    assert all(v.dtype == np.int16 for v in cols.values())
    assert cols["where"].shape == (len(states), m.N_OBJECTS)
    assert env.decode_states(cols) == states
    bad = {k: v.copy() for k, v in cols.items()}
    bad["where"][2, 0] = 40
    with pytest.raises(AntplanError, match="row 2"):
        env.decode_states(bad)
    bad = {k: v.copy() for k, v in cols.items()}
    bad["flags"][5] = 8
    with pytest.raises(AntplanError, match="row 5: flags"):
        env.decode_states(bad)
    empty = env.encode_states([])
    assert env.decode_states(empty) == [] and empty["where"].shape == (0, m.N_OBJECTS)


def test_settle_and_room_of(env):
    where = {"cup1": "servingtable2", "cup2": "countertop"}
    s = make(where, water=["cup1", "cup2"], coffee=["mug1"], sandwich=True)
    t = env.settle(s)
    assert t.water == 1 << OBJ["cup2"] and t.coffee == 0 and not t.sandwich
    assert [env.room_of(p) for p in range(m.N_PLACES)] == [0] * 10 + [1] * 3 + [0]
    with pytest.raises(AntplanError):
        env.room_of(14)


# -- env JSON ---------------------------------------------------------------------------------
def _cost_edits():
    def set_(a, b, v):
        def edit(d):
            d["move_cost"][a][b] = v

        return edit

    def sym(a, b, v):
        def edit(d):
            d["move_cost"][a][b] = d["move_cost"][b][a] = v

        return edit

    return [
        (lambda d: d["move_cost"].pop(), "14 x 14"),
        (lambda d: d["move_cost"][0].pop(), "14 x 14"),
        (set_(0, 1, 5), "symmetric"),
        (sym(0, 1, -3), "integers in"),
        (sym(0, 1, 2.5), "integers in"),
        (sym(0, 1, True), "integers in"),
        (sym(0, 1, 0), "entries >= 1"),
        (set_(3, 3, 1), "zero diagonal"),
        (sym(0, 1, 10**6), "triangle inequality"),
    ]


@pytest.mark.parametrize(("edit", "why"), _cost_edits())
def test_bad_cost_matrices_are_one_line_errors_naming_the_field(env, edit, why):
    data = json.loads(json.dumps(env.to_json()))
    edit(data)
    with pytest.raises(AntplanError, match=f"field 'move_cost'.*{why}") as err:
        Env.from_json(data)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.__setitem__("seed", -1), "field 'seed'"),
        (lambda d: d["config"].__setitem__("colour", 1), "field 'config'.*unknown field 'colour'"),
        (lambda d: d["config"].__setitem__("p_dirty", 2), "p_dirty"),
        (lambda d: d.__setitem__("places", d["places"][::-1]), "field 'places'"),
        (lambda d: d["initial_state"]["where"].__setitem__("bread", "x"), "initial_state"),
        (lambda d: d["tasks"][0].__setitem__("task", "cook"), r"field 'tasks\[0\]'"),
        (lambda d: d["tasks"][0].__setitem__("probability", 0.5), "sum to 1"),
        (lambda d: d["tasks"].append(d["tasks"][0]), "names a task twice"),
        (lambda d: d.pop("layout"), "field 'layout' is missing"),
        (lambda d: d.__setitem__("colour", "red"), "field 'colour': unknown"),
        (lambda d: d["layout"].__setitem__("walls", []), "field 'layout.walls': unknown"),
        (lambda d: d["layout"]["access"]["fountain"].__setitem__(0, 0.05), "access.fountain"),
    ],
)
def test_malformed_envs_name_the_field(env, edit, field):
    data = json.loads(json.dumps(env.to_json()))
    edit(data)
    with pytest.raises(AntplanError, match=field):
        Env.from_json(data)


def test_describe_is_one_line(env):
    text = env.describe()
    assert "\n" not in text and "restaurant" in text and "41 tasks" in text
    assert env.robot_place(env.initial_state) == "start"
    assert "water in cup1" in env.describe_task(env.tasks[0][0])


def test_relocate_respects_the_container_capacity(env):
    from antplan.domains.restaurant.world import RELOCATE_CAPACITY

    rng = np.random.default_rng(11)
    state, seen = env.initial_state, set()
    for _ in range(3000):  # a random walk of proposals: annealing at infinite temperature
        nxt = env.relocate(state, rng)
        env.check_state(nxt)
        moved = [o for o in range(m.N_OBJECTS) if nxt.where[o] != state.where[o]]
        assert len(moved) <= 1
        if moved:
            to = nxt.where[moved[0]]
            assert sum(c == to for c in nxt.where) <= RELOCATE_CAPACITY and nxt.robot == to
            seen.add(to)
        state = nxt
    assert max(np.bincount([c for c in state.where if c >= 0])) <= RELOCATE_CAPACITY
    assert len(seen) == m.N_CONTAINERS  # every container is reached
    full = State(tuple([2] * 5 + [3] * 5 + [4] * 2))
    for _ in range(50):  # only container 4 and the others with room take an object
        nxt = env.relocate(full, rng)
        assert all(sum(c == k for c in nxt.where) <= RELOCATE_CAPACITY for k in range(13))


def test_a_place_outside_the_containers_is_a_problem_naming_the_object(env):
    """``where`` entries run from -1 (held) to the last container; one past either end is a
    problem that names the object."""
    s, mug = env.initial_state, OBJ["mug1"]

    def at(c, held=-1):
        where = list(s.where)
        where[mug] = c
        return replace(s, where=tuple(where), held=held)

    assert at(m.N_CONTAINERS - 1).problems() == [] and at(-1, held=mug).problems() == []
    for c in (-2, m.N_CONTAINERS):
        problems = at(c).problems()
        assert problems and all(isinstance(p, str) for p in problems)
        assert any(p.startswith("where.mug1: ") for p in problems), (c, problems)


def test_a_robot_off_the_places_is_a_problem_giving_the_range(env):
    s = replace(env.initial_state, robot=m.N_PLACES)
    assert f"robot: expected a place index 0-{m.N_PLACES - 1}, got {m.N_PLACES}" in s.problems()


def test_the_quick_validity_test_never_passes_an_invalid_state():
    """State.plainly_valid (check_state's fast path) against problems(): on valid states it
    says True, and on every perturbed one it says True only where problems() is empty."""
    env = generate(3)
    rng = np.random.default_rng(5)
    fields = ("where", "robot", "held", "dirty", "water", "coffee", "machine_water", "fruit")
    bad_values = (-2, -1, 0, 1, 12, 13, 14, 4095, 4096, True, 1.0, None, np.int64(2))
    for s in env.sample_states(40):
        assert s.plainly_valid() and not s.problems()
        for _ in range(25):
            name = fields[int(rng.integers(len(fields)))]
            value = bad_values[int(rng.integers(len(bad_values)))]
            if name == "where":
                where = list(s.where)
                where[int(rng.integers(len(where)))] = value
                bad = replace(s, where=tuple(where))
            else:
                bad = replace(s, **{name: value})
            try:
                problems = bad.problems()
            except TypeError:  # a value problems() cannot even compare
                problems = ["type"]
            if bad.plainly_valid():
                assert not problems, (name, value)
            elif problems:
                with pytest.raises(AntplanError):
                    env.check_state(bad)
