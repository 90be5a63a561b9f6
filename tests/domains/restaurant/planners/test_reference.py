"""The restaurant's pure-Python reference planner on problems whose optimal cost is derived by
hand from the action table and the env's move costs."""

from __future__ import annotations

import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal, Status
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.planners.reference import ReferencePlanner, lower_bound
from antplan.domains.restaurant.state import State
from antplan.planning import get_planner
from antplan.planning.simulate import validate

ENV = get_domain("restaurant").generate(3)
CUP, JAR, MUG = m.OBJECT_INDEX["cup1"], m.OBJECT_INDEX["jar1"], m.OBJECT_INDEX["mug1"]
SHELF = m.CONTAINER_INDEX["cupshelf"]


def state_with(held: int = -1, robot: int = SHELF, **fields) -> State:
    """Every object on the cup shelf except ``held``; other fields as given."""
    where = tuple(-1 if o == held else SHELF for o in range(m.N_OBJECTS))
    return State(where, robot, held, **fields)


def solve(state: State, *atoms: tuple[str, ...]):
    goal = Goal(atoms)
    r = ReferencePlanner(max_nodes=20_000).solve(ENV, state, goal)
    assert r.solved, r.stats
    assert validate(ENV, state, r.actions, goal).cost == r.cost
    assert lower_bound(state, goal) <= r.cost
    return r


def test_a_satisfied_goal_costs_nothing():
    r = solve(state_with(), ("at", "cup1", "cupshelf"), ("hand-free",))
    assert (r.cost, r.actions) == (0, ())


def test_fill_costs_1000_without_a_jar_of_water():
    r = solve(state_with(CUP, m.FOUNTAIN), ("has-water", "cup1"))
    assert (r.cost, r.actions) == (m.FILL, (("fill", "cup1"),))


def test_refill_from_a_jar_costs_50():
    where = tuple(-1 if o == CUP else m.FOUNTAIN if o == JAR else SHELF for o in range(12))
    s = State(where, m.FOUNTAIN, CUP, water=1 << JAR)
    r = solve(s, ("has-water", "cup1"))
    assert (r.cost, r.actions) == (m.REFILL, (("refill", "cup1", "jar1", "fountain"),))


def test_carrying_costs_the_move_and_the_place():
    table = m.TABLES[0]
    r = solve(state_with(CUP), ("at", "cup1", m.CONTAINERS[table]), ("hand-free",))
    assert r.cost == int(ENV.move_cost[SHELF, table]) + m.PLACE


def test_washing_where_it_stands():
    where = tuple(m.DISHWASHER if o == MUG else SHELF for o in range(12))
    r = solve(State(where, m.COUNTERTOP, dirty=1 << MUG), ("clean", "mug1"))
    assert r.cost == int(ENV.move_cost[m.COUNTERTOP, m.DISHWASHER]) + m.WASH


def test_the_node_limit_and_options():
    s = state_with()
    goal = Goal((("has-coffee", "mug1"), ("at", "mug1", "servingtable1")))
    assert ReferencePlanner(max_nodes=3).solve(ENV, s, goal).status is Status.OUT_OF_MEMORY
    for bad in (0, -1, 2.0, True):
        with pytest.raises(AntplanError, match="max_nodes"):
            ReferencePlanner(max_nodes=bad)
    assert isinstance(get_planner("python", domain="restaurant"), ReferencePlanner)
