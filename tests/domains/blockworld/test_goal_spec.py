"""Env.goal_spec: the one reader of blockworld goal atoms, and everything that uses it."""

import copy

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains.blockworld import Env, State
from antplan.domains.blockworld.pddl import goal_atoms_pddl
from antplan.domains.blockworld.planners.macro import goal_targets
from markers import HAS_NATIVE


def _region_of(env, loc: int) -> str:
    return env.regions[env.locations[loc].region].name


def test_names_resolve_case_insensitively_to_the_envs_spelling(env):
    a, b, red = env.blocks[0].name, env.blocks[1].name, env.regions[0].name
    loc = env.regions[1].locations[0]
    canonical = {
        ("IN-REGION", a.lower(), red.upper()): ("in-region", a, red),
        ("at", b.lower(), env.place_names[loc].upper()): ("at", b, env.place_names[loc]),
        ("hand-empty",): ("hand-empty",),
    }
    goal = Goal(tuple(canonical))
    spec = env.goal_spec(goal)
    assert spec.region == {0: 0} and spec.at == {1: loc} and spec.hand_empty
    assert spec.conflict == ""
    assert spec.atoms == tuple(canonical[atom] for atom in goal.atoms)  # the goal's order
    assert env.goal_spec(goal) is spec  # cached in env.memo
    assert goal_atoms_pddl(env, goal) == ["(" + " ".join(t) + ")" for t in spec.atoms]


def test_satisfies_reads_the_spec(env):
    s = env.initial_state
    b, loc = 0, s.blocks[0]
    here = Goal((("in-region", env.blocks[b].name, _region_of(env, loc)),))
    assert env.satisfies(s, here)
    assert env.satisfies(s, env.state_goal(s))
    held = State((-1,) + s.blocks[1:], loc, 0)
    assert not env.satisfies(held, here)
    assert not env.satisfies(held, Goal((("hand-empty",),)))
    assert env.satisfies(s, Goal((("hand-empty",),)))
    elsewhere = next(r.name for i, r in enumerate(env.regions) if i != env.locations[loc].region)
    assert not env.satisfies(s, Goal((("in-region", env.blocks[b].name, elsewhere),)))


def _conflicts(env) -> list[tuple[str, Goal]]:
    a, b = env.blocks[0].name, env.blocks[1].name
    l0, l1 = env.place_names[0], env.place_names[1]
    red = env.regions[0]
    other = next(r.name for r in env.regions if r.name != _region_of(env, 0))
    return [
        (f"goal puts block {a} at two locations", Goal((("at", a, l0), ("at", a, l1)))),
        (f"goal puts two blocks at {l0}", Goal((("at", a, l0), ("at", b, l0)))),
        (f"goal puts block {a} in two regions", Goal((("at", a, l0), ("in-region", a, other)))),
        (
            f"goal puts block {a} in two regions",
            Goal((("in-region", a, red.name), ("in-region", a, other))),
        ),
        (
            f"which holds only {len(red.locations)}",
            Goal(tuple(("in-region", x.name, red.name) for x in env.blocks)),
        ),
    ]


def test_unsatisfiable_goals_are_refused_and_never_satisfied(env):
    for message, goal in _conflicts(env):
        assert message in env.goal_spec(goal, check=False).conflict
        for use in (
            env.check_goal,
            lambda g: goal_atoms_pddl(env, g),
            lambda g: goal_targets(env, g),
        ):
            with pytest.raises(AntplanError, match=message):
                use(goal)
        assert not env.satisfies(env.initial_state, goal)


@pytest.mark.parametrize(
    "atom, message",
    [
        (("on", "A", "B"), "is not a blockworld goal atom"),
        (("in-region", "A"), "is not a blockworld goal atom"),
        (("hand-empty", "A"), "is not a blockworld goal atom"),
        (("in-region", "ZZ", "red"), "unknown block 'ZZ'"),
        (("in-region", "A", "pink"), "unknown region 'pink'"),
        (("at", "A", "start"), "robot's start"),
    ],
)
def test_bad_atoms_give_the_same_one_line_error_everywhere(env, atom, message):
    goal = Goal((atom,))
    users = [
        lambda: env.check_goal(goal),
        lambda: env.satisfies(env.initial_state, goal),
        lambda: env.pddl_problem(env.initial_state, goal),
        lambda: goal_targets(env, goal),
    ]
    if HAS_NATIVE:
        from antplan.domains.blockworld.planners.native import goal_arrays

        users.append(lambda: goal_arrays(env, goal))
    for use in users:
        with pytest.raises(AntplanError, match=message) as info:
            use()
        assert "\n" not in str(info.value)


def test_planner_views_of_a_goal_agree_with_the_spec(env):
    a, b = env.blocks[0].name, env.blocks[1].name
    loc = env.regions[1].locations[0]
    goal = Goal(
        (
            ("in-region", a, env.regions[0].name),
            ("at", b, env.place_names[loc]),
            ("in-region", b, _region_of(env, loc)),
        )
    )
    targets, hand_empty = goal_targets(env, goal)
    assert targets == {0: frozenset(env.regions[0].locations), 1: frozenset({loc})}
    assert not hand_empty
    if HAS_NATIVE:
        from antplan.domains.blockworld.planners.native import goal_arrays

        region, at, he = goal_arrays(env, goal)
        want_region = np.full(len(env.blocks), -1)
        want_region[[0, 1]] = [0, env.locations[loc].region]
        want_at = np.full(len(env.blocks), -1)
        want_at[1] = loc
        assert region.tolist() == want_region.tolist() and at.tolist() == want_at.tolist()
        assert not he


def test_from_json_names_the_initial_state_field_once(env):
    data = copy.deepcopy(env.to_json())
    del data["initial_state"]
    with pytest.raises(AntplanError, match=r"^field 'initial_state' is missing$"):
        Env.from_json(data)
