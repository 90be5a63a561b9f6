"""The pure-Python macro planner: A* equals Dijkstra, equals Fast Downward, plans replay."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from antplan.core.types import Goal, Status
from antplan.domains.blockworld import State, generate
from antplan.domains.blockworld.planners.macro import MacroPlanner, expand_macros, goal_targets
from antplan.planning.fast_downward import FastDownward
from antplan.planning.simulate import validate


def _problems(count: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        env = generate(40 + i % 8)
        state = env.random_state(rng, robot=int(rng.integers(env.n_locations + 1)))
        if i % 4 == 3:
            b = int(rng.integers(len(env.blocks)))
            state = State(
                tuple(-1 if j == b else x for j, x in enumerate(state.blocks)), state.robot, b
            )
        if i % 3 == 2:
            b = int(rng.integers(len(env.blocks)))
            goal = env.state_goal(
                {env.blocks[b].name: env.place_names[int(rng.integers(env.n_locations))]}
            )
        else:
            goal = env.tasks[int(rng.integers(len(env.tasks)))][0].goal()
        out.append((env, state, goal))
    return out


def test_astar_equals_dijkstra_and_plans_replay():
    astar, dijkstra = MacroPlanner(), MacroPlanner(heuristic=False)
    for env, state, goal in _problems(24, seed=1):
        a, d = astar.solve(env, state, goal), dijkstra.solve(env, state, goal)
        assert a.status is Status.SOLVED and a.cost == d.cost
        assert validate(env, state, a.actions, goal).cost == a.cost
        assert a.stats["expanded"] <= d.stats["expanded"]


@pytest.mark.fd
def test_macro_matches_fast_downward():
    probs = _problems(16, seed=2)
    fd, planner = FastDownward(), MacroPlanner()
    with ThreadPoolExecutor(2) as pool:
        oracle = list(pool.map(lambda p: fd.solve(*p), probs))
    for (env, state, goal), ref in zip(probs, oracle, strict=True):
        assert planner.solve(env, state, goal).cost == ref.cost


def test_expand_macros_skips_zero_moves_and_places_held_block():
    env = generate(0)
    s = env.initial_state
    a_loc = s.blocks[0]
    free = sorted(set(range(env.n_locations)) - set(s.blocks))
    at_a = State(s.blocks, a_loc)  # robot already stands at block A
    acts = expand_macros(env, at_a, [(a_loc, free[0])])
    assert [x[0] for x in acts] == ["pick", "move", "place"]
    held = State(tuple(-1 if i == 0 else x for i, x in enumerate(s.blocks)), free[0], 0)
    acts = expand_macros(env, held, [(-1, free[0])])
    assert acts == (
        (
            "place",
            env.blocks[0].name,
            env.place_names[free[0]],
            env.regions[env.locations[free[0]].region].name,
        ),
    )


def test_goal_targets_and_already_satisfied():
    env = generate(0)
    s = env.initial_state
    goal = env.state_goal(s)
    targets, hand_empty = goal_targets(env, Goal(goal.atoms + (("hand-empty",),)))
    assert hand_empty and targets == {b: frozenset({loc}) for b, loc in enumerate(s.blocks)}
    r = MacroPlanner().solve(env, s, goal)
    assert r.cost == 0 and r.actions == ()
