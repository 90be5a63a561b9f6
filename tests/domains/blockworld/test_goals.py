"""Alternate goal states (Alg. 1) against a brute-force enumeration of all states."""

import itertools

import numpy as np

from antplan.anticipation.planners import MAX_CANDIDATES
from antplan.domains.blockworld import State, generate
from antplan.domains.blockworld.goals import alternate_goal_states, manipulated_blocks
from antplan.planning.simulate import validate


def _planner():
    from antplan.planning import get_planner

    return get_planner()


def _small_envs(n):
    out, seed = [], 20000
    while len(out) < n:
        env = generate(seed)
        if len(env.blocks) <= 6 and env.n_locations <= 10:
            out.append(env)
        seed += 1
    return out


def _brute_force(env, state0, task, manipulated):
    """Every full placement of all blocks, filtered by the definition (slow, obvious)."""
    keep = set(range(len(env.blocks))) - set(manipulated)
    out = set()
    for locs in itertools.permutations(range(env.n_locations), len(env.blocks)):
        if any(locs[b] != state0.blocks[b] for b in keep):
            continue
        if env.satisfies(State(locs, 0), task.goal()):
            out.add(locs)
    return out


def test_candidates_are_exactly_the_satisfying_placements_and_include_myopic():
    planner = _planner()
    rng = np.random.default_rng(7)
    checked = 0
    for env in _small_envs(3):
        for _ in range(4):
            state = env.random_state(rng)
            task = env.tasks[int(rng.integers(len(env.tasks)))][0]
            result = planner.solve(env, state, task.goal())
            end = validate(env, state, result.actions, task.goal()).end
            moved = manipulated_blocks(env, result.actions)
            cands = alternate_goal_states(env, state, task, end, moved, MAX_CANDIDATES)
            assert cands == env.alternate_goal_states(state, task, result.actions, end, 5000)
            assert cands[0] == end
            assert all(env.satisfies(c, task.goal()) and c.held == -1 for c in cands)
            assert len({c.blocks for c in cands}) == len(cands)
            assert {c.blocks for c in cands} == _brute_force(env, state, task, moved)
            # robot: where the last manipulated block is placed (pi's own end for pi's state)
            if moved:
                assert all(c.robot == c.blocks[moved[-1]] for c in cands)
            checked += len(cands)
    assert checked > 12


def test_manipulated_blocks_orders_by_last_place(env):
    names = [b.name for b in env.blocks]
    acts = [
        ("pick", names[0], "x", "r"),
        ("place", names[0], "y", "r"),
        ("pick", names[1], "x", "r"),
        ("place", names[1], "y", "r"),
        ("pick", names[0], "y", "r"),
        ("place", names[0], "x", "r"),
    ]
    assert manipulated_blocks(env, acts) == [1, 0]
    assert manipulated_blocks(env, []) == []


def test_no_manipulated_blocks_gives_only_the_end_state(env):
    task = env.tasks[0][0]
    s = env.initial_state
    assert alternate_goal_states(env, s, task, s, [], MAX_CANDIDATES) == [s]


def test_cap_is_deterministic_and_keeps_myopic_first():
    env = generate(20000)
    task = env.tasks[0][0]
    # a synthetic plan end state satisfying the task, every block "manipulated": many placements
    rng = np.random.default_rng(3)
    while True:
        s = env.random_state(rng)
        if env.satisfies(s, task.goal()):
            break
    moved = list(range(len(env.blocks)))
    full = alternate_goal_states(env, s, task, s, moved, limit=10**6)
    capped = alternate_goal_states(env, s, task, s, moved, limit=50)
    assert len(full) > 50
    assert len(capped) == 50 and capped[0] == s
    assert capped == alternate_goal_states(env, s, task, s, moved, limit=50)
    assert {c.blocks for c in capped} <= {c.blocks for c in full}
    assert len({c.blocks for c in capped}) == 50
