"""The restaurant's PDDL (issue 12): plain STRIPS with action costs that unified-planning reads,
the same transitions as ``Env.apply``, and Fast Downward's ``astar(lmcut())`` plans that replay
in the simulator and that unified-planning's validator accepts."""

import itertools
import re

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant import pddl
from antplan.domains.restaurant.state import State
from antplan.planning import get_planner

up_io = pytest.importorskip("unified_planning.io")
up_plans = pytest.importorskip("unified_planning.plans")
up_engines = pytest.importorskip("unified_planning.engines")

# Only these features: a classical problem with typing and static action costs.
PLAIN_FEATURES = {
    "ACTION_BASED",
    "FLAT_TYPING",
    "HIERARCHICAL_TYPING",
    "ACTIONS_COST",
    "STATIC_FLUENTS_IN_ACTIONS_COST",
    "INT_NUMBERS_IN_ACTIONS_COST",
    "REAL_NUMBERS_IN_ACTIONS_COST",
}
# The spec's action table: name -> parameter types, in the Action tuple's order.
SPEC_PARAMETERS = {
    "move": ("spot", "container"),
    "pick": ("item", "container"),
    "place": ("item", "container"),
    "fill": ("item",),
    "refill": ("item", "item", "container"),
    "pour": ("item",),
    "drain": ("item",),
    "make-coffee": ("item",),
    "wash": ("item",),
    "apply-spread": ("item", "item", "item"),
    "make-fruit-bowl": ("item", "item", "item"),
}


@pytest.fixture(scope="module")
def env():
    return get_domain("restaurant").generate(0)


@pytest.fixture(scope="module")
def up_initial(env):
    """The problem of the initial state, read once (the transition test resets its init)."""
    return up_problem(env, env.initial_state, Goal((("hand-free",),)))


def metric_costs(seed: int = 0) -> np.ndarray:
    """A symmetric metric (14, 14) matrix, built by hand: rounded plane distances, closed."""
    pts = np.random.default_rng(seed).uniform(0, 100, (m.N_PLACES, 2))
    d = np.rint(np.linalg.norm(pts[:, None] - pts[None], axis=-1)).astype(np.int64) + 1
    np.fill_diagonal(d, 0)
    for k in range(m.N_PLACES):
        d = np.minimum(d, d[:, [k]] + d[[k], :])
    return d


def up_problem(env, state, goal):
    return up_io.PDDLReader().parse_problem_string(env.pddl_domain(), env.pddl_problem(state, goal))


def up_plan(problem, actions):
    by_name = {a.name: a for a in problem.actions}
    objects = {o.name: o for o in problem.all_objects}
    return up_plans.SequentialPlan(
        [up_plans.ActionInstance(by_name[a[0]], [objects[x] for x in a[1:]]) for a in actions]
    )


def replay(env, state, actions):
    cost = 0
    for action in actions:
        state, c = env.apply(state, action)
        cost += c
    return state, cost


def holding_state(env):
    """The initial state after walking to knife1 and picking it up."""
    s = env.initial_state
    c = m.CONTAINERS[s.where[m.KNIFE]]
    s, _ = replay(env, s, [("move", "start", c), ("pick", "knife1", c)])
    return s


# -- the text ---------------------------------------------------------------------------------


def test_domain_is_plain_strips_with_action_costs(env, up_initial):
    text = pddl.domain_text()
    assert "(:requirements :strips :typing :action-costs)" in text
    problem = up_initial
    assert problem.kind.features <= PLAIN_FEATURES, problem.kind.features - PLAIN_FEATURES
    body = re.sub(r";.*", "", text)
    for keyword in ("forall", "exists", "(or ", "(when ", "(imply ", "(= ?"):
        assert keyword not in body, keyword
    preconditions = re.findall(r":precondition (.*?):effect", body, re.S)
    assert len(preconditions) == len(SPEC_PARAMETERS)
    assert not any("(not " in p for p in preconditions)
    assert "(:metric minimize (total-cost))" in env.pddl_problem(
        env.initial_state, Goal((("hand-free",),))
    )


def test_every_spec_action_with_its_parameter_order(env, up_initial):
    """Names and parameter types; the transition test below checks the argument roles."""
    problem = up_initial
    got = {a.name: tuple(p.type.name for p in a.parameters) for a in problem.actions}
    assert got == SPEC_PARAMETERS
    # Every ground action of the simulator is a well-typed instance of the PDDL action.
    types = {o.name: o.type for o in problem.all_objects}
    for action in env.ground_actions():
        params = problem.action(action[0]).parameters
        assert len(params) == len(action) - 1, action
        for p, arg in zip(params, action[1:], strict=True):
            assert types[arg].is_subtype(p.type), (action, arg, p.type)


def test_clear_expands_to_not_at_over_every_object():
    goal = Goal((("clear", "countertop"), ("hand-free",), ("at", "mug1", "dishwasher")))
    atoms = pddl.goal_atoms_pddl(goal)
    expected = {f"(not-at {o} countertop)" for o in m.OBJECTS}
    assert set(atoms) == expected | {"(hand-free)", "(at mug1 dishwasher)"}
    assert len(atoms) == len(m.OBJECTS) + 2
    text = pddl.problem_from(metric_costs(), State(tuple([0] * m.N_OBJECTS)), goal)
    assert "(not " not in text.split("(:goal")[1]


def test_goal_atoms_map_one_to_one():
    atoms = [
        ("hand-free",),
        ("at", "cup1", "servingtable2"),
        ("has-water", "cup2"),
        ("has-coffee", "mug1"),
        ("empty", "jar1"),
        ("clean", "bowl1"),
        ("dirty", "knife1"),
        ("spread-applied", "bread"),
        ("in-bowl", "apple", "bowl1"),
        ("machine-water",),
        ("machine-dry",),
    ]
    assert pddl.goal_atoms_pddl(Goal(tuple(atoms))) == [
        "(" + " ".join(a) + ")" for a in Goal(tuple(atoms)).atoms
    ]
    for bad in (("on", "cup1", "dishwasher"), ("at", "cup1"), ("clear", "start")):
        with pytest.raises(AntplanError, match="goal atom"):
            pddl.goal_atoms_pddl(Goal((bad,)))


def test_problem_writes_complements_and_move_costs():
    cost = metric_costs(3)
    where = list(range(m.N_OBJECTS))
    where[m.OBJECT_INDEX["mug2"]] = -1
    state = State(
        tuple(where), robot=m.START, held=m.OBJECT_INDEX["mug2"], dirty=1 << 2, water=1 << 5
    )
    text = pddl.problem_from(cost, state, Goal((("clear", "dishwasher"),)))
    assert "(holding mug2)" in text and "(hand-free)" not in text.split(":goal")[0]
    assert all(f"(not-at mug2 {c})" in text for c in m.CONTAINERS)  # held: at no container
    assert "(at cup1 breadshelf)" in text and "(not-at cup1 breadshelf)" not in text
    assert (
        len(re.findall(r"\((?:not-)?at ", text.split(":goal")[0])) == m.N_OBJECTS * m.N_CONTAINERS
    )
    assert "(dirty mug2)" in text and "(clean mug1)" in text and "(clean apple)" in text
    assert "(has-water jar1)" in text and "(empty jar1)" not in text and "(empty mug2)" in text
    assert "(machine-dry)" in text and "(no-spread)" in text and "(robot-at start)" in text
    routes = re.findall(r"\(route (\S+) (\S+)\)", text)
    assert len(routes) == m.N_PLACES * m.N_CONTAINERS - m.N_CONTAINERS
    assert all(a != b and b != "start" for a, b in routes)
    a, b = m.PLACE_INDEX["start"], m.CONTAINER_INDEX["countertop"]
    assert f"(= (move-cost start countertop) {cost[a, b]})" in text
    with pytest.raises(AntplanError, match="move_cost"):
        pddl.problem_from(cost[:13, :13], state, Goal((("hand-free",),)))


# -- the transitions agree with Env.apply -----------------------------------------------------


def _dynamic_atoms(problem):
    """Every ground atom of a non-static predicate: (PDDL text, unified-planning expression)."""
    statics = {name for name, _ in pddl.STATIC_ATTRIBUTES} | {"route"}
    for f in problem.fluents:
        if f.name in statics or not f.type.is_bool_type():
            continue
        for args in itertools.product(*(list(problem.objects(p.type)) for p in f.signature)):
            yield "(" + " ".join([f.name, *(a.name for a in args)]) + ")", f(*args)


def transition_states():
    """States in which, between them, every kind of action applies to some object, and in
    which each precondition of the recipes and of pour's tank fails once."""
    o, c = m.OBJECT_INDEX, m.CONTAINER_INDEX
    base = [c["dishshelf"]] * m.N_OBJECTS
    base[o["cup2"]] = base[o["mug2"]] = c["dishwasher"]

    def state(robot, held, changes, **kw):
        where = list(base)
        for name, place in changes.items():
            where[o[name]] = c[place] if place else -1
        return State(tuple(where), c[robot], o[held] if held else -1, **kw)

    filled = 1 << o["jar1"] | 1 << o["mug1"]
    counter = dict.fromkeys(("bread", "orangespread", "apple", "bowl1"), "countertop")
    return [
        state("fountain", "cup1", {"cup1": None, "jar1": "fountain"}, water=filled),
        state("fountain", "mug1", {"mug1": None}, water=filled, dirty=1 << o["cup1"]),
        state(
            "coffeemachine",
            "mug1",
            {"mug1": None, "cup1": "coffeemachine", "coffeegrinds": "coffeemachine"},
            water=filled,
            machine_water=True,
        ),
        state("coffeemachine", "mug1", {"mug1": None}, water=filled),
        state("dishwasher", None, {}, dirty=1 << o["cup2"] | 1 << o["mug2"]),
        state("countertop", "knife1", {"knife1": None, **counter}),
        # Recipes blocked by a dirty bowl, a made sandwich, a dirty knife.
        state(
            "countertop", "knife1", {"knife1": None, **counter}, dirty=1 << m.BOWL, sandwich=True
        ),
        state("countertop", "knife1", {"knife1": None, **counter}, dirty=1 << m.KNIFE),
    ]


def test_pddl_transitions_match_the_simulator(env, up_initial):
    """In states where each kind of action applies: the PDDL's applicable ground actions are
    the simulator's, and each PDDL successor's atoms are those of ``Env.apply``'s successor
    (complements included). The problem is read once; each state is set as its initial state."""
    problem = up_initial.clone()
    atoms = list(_dynamic_atoms(problem))
    applied = set()
    for state in transition_states():
        env.check_state(state)
        true = set(pddl.init_atoms(state))
        for text, expr in atoms:
            problem.set_initial_value(expr, text in true)
        sim = up_engines.UPSequentialSimulator(problem)
        start = sim.get_initial_state()
        applicable = {
            (a.name, *(p.object().name for p in params)): (a, params)
            for a, params in sim.get_applicable_actions(start)
        }
        assert set(applicable) == set(env.applicable_actions(state)), state
        for action, (up_action, params) in applicable.items():
            succ, _ = env.apply(state, action)
            up_succ = sim.apply(start, up_action, params)
            got = {text for text, expr in atoms if up_succ.get_value(expr).bool_constant_value()}
            assert got == set(pddl.init_atoms(succ)), action
            applied.add(action[0])
    assert applied == set(SPEC_PARAMETERS)


# -- Fast Downward ----------------------------------------------------------------------------


def fd_cases(env):
    """(state, goal) pairs: one task of every family from the initial state (dirty mug1 and
    cup2) or from a state holding knife1, and an exact state goal two objects away."""
    s0, s1 = env.initial_state, holding_state(env)
    assert s0.dirty >> m.OBJECT_INDEX["cup2"] & 1 and s1.held == m.KNIFE
    tasks = {str(t): t for t, _ in env.tasks}
    pick = [
        (s0, "serve-water cup1 servingtable1"),
        (s0, "serve-sandwich servingtable1"),
        (s0, "clean cup2"),
        (s1, "serve-coffee mug2 servingtable3"),
        (s1, "clear countertop"),
        (s1, "place mug1 cupshelf"),
    ]
    cases = [(s, tasks[t].goal()) for s, t in pick]
    moves = [("move", "start", "dishwasher"), ("pick", "mug2", "dishwasher")]
    moves += [("move", "dishwasher", "countertop"), ("place", "mug2", "countertop")]
    moves += [("pick", "bread", "countertop"), ("move", "countertop", "servingtable1")]
    target, _ = replay(env, s0, moves + [("place", "bread", "servingtable1")])
    cases.append((s0, env.state_goal(target)))
    return cases


@pytest.fixture(scope="module")
def solved(env):
    fd = get_planner("fd", domain="restaurant", search="astar(lmcut())", time_limit=60)
    return [(s, g, fd.solve(env, s, g)) for s, g in fd_cases(env)]


@pytest.mark.fd
def test_fd_lmcut_plans_replay_in_the_simulator(env, solved):
    for state, goal, result in solved:
        assert result.solved, (goal, result.stats)
        end, cost = replay(env, state, result.actions)
        assert cost == result.cost and env.satisfies(end, goal), goal
    assert any(r.cost > 0 for _, _, r in solved)


def _validate(env, state, goal, result):
    problem = up_problem(env, state, goal)
    verdict = up_engines.SequentialPlanValidator().validate(
        problem, up_plan(problem, result.actions)
    )
    assert verdict.status == up_engines.ValidationResultStatus.VALID, goal
    (cost,) = verdict.metric_evaluations.values()
    assert int(cost) == result.cost, (goal, cost, result.cost)
    return problem


@pytest.mark.fd
def test_unified_planning_validates_fd_plans(env, solved):
    """Three plans here (``-m slow`` checks 20); a plan missing its last step is rejected."""
    for state, goal, result in solved[:3]:
        problem = _validate(env, state, goal, result)
    broken = up_plan(problem, result.actions[:-1])
    verdict = up_engines.SequentialPlanValidator().validate(problem, broken)
    assert verdict.status == up_engines.ValidationResultStatus.INVALID


@pytest.mark.fd
@pytest.mark.slow
def test_unified_planning_validates_20_fd_plans(env, solved):
    """The issue's check: 20 Fast Downward plans, including sampled states of a second env."""
    other = get_domain("restaurant").generate(1)
    fd = get_planner("fd", domain="restaurant", search="astar(lmcut())", time_limit=60)
    cases = [(env, s, g, r) for s, g, r in solved]
    fast = [t for t, _ in other.tasks if t.family in ("cleaning", "clear", "organising")]
    fast += [t for t, _ in other.tasks if t.kind == "serve-water"]
    for k, state in enumerate(other.sample_states(5)):
        for task in fast[k::5][:3]:
            cases.append((other, state, task.goal(), fd.solve(other, state, task.goal())))
    assert len(cases) >= 20
    for e, state, goal, result in cases:
        assert result.solved, (goal, result.stats)
        _validate(e, state, goal, result)
