"""The simulator applies plans action by action and rejects inapplicable actions."""

import pytest

from antplan.core.types import InvalidAction
from antplan.domains.blockworld import State
from antplan.domains.blockworld.world import START
from antplan.planning.simulate import simulate, validate


def region_of(env, loc):
    return env.regions[env.locations[loc].region].name


@pytest.fixture
def setting(env):
    s = env.initial_state
    occupied = s.blocks[0]
    other = s.blocks[1]
    free = next(loc for loc in range(env.n_locations) if loc not in s.blocks)
    return env, s, occupied, other, free


def test_a_valid_plan_sums_its_costs(setting):
    env, s, loc, _, free = setting
    a, L, F = env.blocks[0].name, env.place_names[loc], env.place_names[free]
    plan = [
        ("move", START, L),
        ("pick", a, L, region_of(env, loc)),
        ("move", L, F),
        ("place", a, F, region_of(env, free)),
    ]
    trace = simulate(env, s, plan)
    expected = int(env.move_cost[env.start_place, loc] + env.move_cost[loc, free]) + 200
    assert trace.cost == expected and len(trace.states) == 5
    assert trace.end.blocks[0] == free and trace.end.held == -1 and trace.end.robot == free
    validate(env, s, plan, env.state_goal(trace.end))
    with pytest.raises(InvalidAction, match="does not satisfy"):
        validate(env, s, plan[:2], env.state_goal(trace.end))


def test_rejects_bad_actions(setting):
    env, s, loc, other, free = setting
    a, b = env.blocks[0].name, env.blocks[1].name
    L, OL, F = env.place_names[loc], env.place_names[other], env.place_names[free]
    at_l = State(s.blocks, loc)
    holding_a = State((-1,) + s.blocks[1:], loc, 0)
    cases = [
        (s, ("move", L, F), "robot is at start"),  # wrong robot place
        (s, ("pick", a, L, region_of(env, loc)), "robot is at start"),
        (at_l, ("pick", b, L, region_of(env, loc)), f"block {b} is not at"),
        (State(s.blocks, other, -1), ("place", b, OL, region_of(env, other)), "does not hold"),
        (
            State((-1,) + s.blocks[1:], other, 0),
            ("place", a, OL, region_of(env, other)),
            "occupied",
        ),  # occupied location
        (
            State(holding_a.blocks, other, 0),
            ("pick", b, OL, region_of(env, other)),
            "hand is not empty",
        ),  # pick with a full hand
        (at_l, ("pick", a, L, "nowhere"), "unknown region"),
        (at_l, ("fly", L), "unknown action"),
        (at_l, ("move", "moon", L), "unknown place"),
    ]
    wrong_region = next(r.name for r in env.regions if r.name != region_of(env, loc))
    cases.append((at_l, ("pick", a, L, wrong_region), "not in region"))
    for state, action, message in cases:
        with pytest.raises(InvalidAction, match=message):
            simulate(env, state, [action])


def test_error_names_the_failing_step(setting):
    env, s, loc, _, free = setting
    L, F = env.place_names[loc], env.place_names[free]
    with pytest.raises(InvalidAction, match=r"action 1 \('move'"):
        simulate(env, s, [("move", START, L), ("move", F, L)])
