"""The native planner against Fast Downward (the oracle) and the pure-Python macro A*.

Problems cover one- and two-directive tasks, target regions full of other blocks, obstacles,
exact goal states (random target placements and near-by full goal states), states holding a
block and goals that need an empty hand. Every native plan is replayed in the simulator.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal, Status
from antplan.domains.blockworld import Block, State, WorldConfig, generate
from antplan.domains.blockworld.planners.macro import MacroPlanner
from antplan.domains.blockworld.planners.native import (
    NativePlanner,
    cost_matrix,
    solve_many_states,
    solve_many_tasks,
)
from antplan.planning.fast_downward import LMCUT, FastDownward
from antplan.planning.simulate import validate
from markers import requires_native

pytestmark = requires_native

KINDS = ("task", "task", "full", "exact", "near")


def _random_macro(env, state: State, rng) -> State:
    blocks = list(state.blocks)
    free = sorted(set(range(env.n_locations)) - set(blocks))
    b = int(rng.integers(len(blocks)))
    blocks[b] = int(rng.choice(free))
    return State(tuple(blocks), blocks[b])


def make_problem(env, rng, kind: str, max_exact: int = 4) -> tuple[State, Goal]:
    """One random (state, goal) problem of the given kind in ``env``."""
    n, n_loc = len(env.blocks), env.n_locations
    robot = int(rng.integers(n_loc + 1))
    state = env.random_state(rng, robot=robot)
    if kind in ("task", "full"):
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        goal = task.goal()
        if kind == "full":
            # Fill the first directive's target region with other (non-goal) blocks.
            named = {env.block(b) for b, _ in task.directives}
            region = env.regions[env.region(task.directives[0][1])]
            others = [b for b in range(n) if b not in named]
            fill = rng.choice(others, size=min(len(others), len(region.locations)), replace=False)
            rest_locs = [loc for loc in rng.permutation(n_loc) if loc not in region.locations]
            blocks = [-2] * n
            for b, loc in zip(fill, region.locations, strict=False):
                blocks[int(b)] = loc
            rest = iter(rest_locs)
            blocks = [int(next(rest)) if loc == -2 else int(loc) for loc in blocks]
            state = State(tuple(blocks), robot)
    elif kind == "exact":
        k = int(rng.integers(1, min(max_exact, n) + 1))
        chosen = rng.choice(n, size=k, replace=False)
        locs = rng.choice(n_loc, size=k, replace=False)
        goal = env.state_goal(
            {
                env.blocks[int(b)].name: env.place_names[int(loc)]
                for b, loc in zip(chosen, locs, strict=True)
            }
        )
    else:  # "near": a full goal state a few macro steps away
        target = state
        for _ in range(int(rng.integers(1, 4))):
            target = _random_macro(env, target, rng)
        goal = env.state_goal(target)
    if rng.random() < 0.2:
        b = int(rng.integers(n))
        blocks = list(state.blocks)
        blocks[b] = -1
        state = State(tuple(blocks), robot, b)
    if rng.random() < 0.15:
        goal = Goal(goal.atoms + (("hand-empty",),))
    return state, goal


def problems(count: int, seed: int, env_seeds: range, max_exact: int = 4) -> list:
    rng = np.random.default_rng(seed)
    envs = [generate(s) for s in env_seeds]
    out = []
    for i in range(count):
        env = envs[i % len(envs)]
        out.append((env, *make_problem(env, rng, KINDS[i % len(KINDS)], max_exact)))
    return out


def _check_against_fd(probs: list) -> None:
    native = NativePlanner()
    hmax, lmcut = FastDownward(time_limit=30), FastDownward(search=LMCUT, time_limit=300)

    def fd_solve(p):
        # hmax (the paper's configuration) needs minutes on a rare exact goal: LM-cut, equally
        # optimal, then decides it.
        ref = hmax.solve(*p)
        return lmcut.solve(*p) if ref.status is Status.TIMEOUT else ref

    with ThreadPoolExecutor(2) as pool:  # each FD call runs in its own temporary directory
        oracle = list(pool.map(fd_solve, probs))
    for (env, state, goal), ref in zip(probs, oracle, strict=True):
        assert ref.status is Status.SOLVED, (env.seed, state, goal, ref.stats)
        got = native.solve(env, state, goal)
        assert got.status is Status.SOLVED
        assert got.cost == ref.cost, (env.seed, state, str(goal), got.cost, ref.cost)
        assert validate(env, state, got.actions, goal).cost == got.cost


def _covers_obstacles_and_held_blocks(probs: list) -> None:
    assert any(env.obstacles for env, _, _ in probs)
    assert any(s.held >= 0 for _, s, _ in probs)


FD_PARTS = 4
"""The default check's 100 problems in four tests of 25 (every fourth problem), so that a
parallel run (docs/testing.md) spreads them over its workers instead of ending on one."""


def _fd_problems() -> list:
    return problems(100, seed=2026, env_seeds=range(10000, 10030), max_exact=2)


def test_the_fast_downward_problems_cover_obstacles_and_held_blocks():
    _covers_obstacles_and_held_blocks(_fd_problems())


@pytest.mark.fd
@pytest.mark.parametrize("part", range(FD_PARTS))
def test_native_matches_fast_downward(part):
    """100 problems in all (3,000 under ``-m slow``): identical optimal costs; every native
    plan replays with its cost. (Each Fast Downward call costs about 0.45 s, most of it the
    translator, so the count is what the default suite's time allows.)"""
    _check_against_fd(_fd_problems()[part::FD_PARTS])


@pytest.mark.slow
@pytest.mark.fd
def test_native_matches_fast_downward_slow():
    probs = problems(3000, seed=7, env_seeds=range(10100, 10400), max_exact=2)
    _covers_obstacles_and_held_blocks(probs)
    _check_against_fd(probs)


def test_native_matches_python_reference():
    """Many more problems against the pure-Python macro A* (cheap)."""
    native, python = NativePlanner(), MacroPlanner()
    # (The plain Python search is slow on exact goals with many evictions: at most 2 named.)
    for env, state, goal in problems(600, seed=11, env_seeds=range(20, 70), max_exact=2):
        got, ref = native.solve(env, state, goal), python.solve(env, state, goal)
        assert got.cost == ref.cost, (env.seed, state, str(goal))
        assert validate(env, state, got.actions, goal).cost == got.cost


def test_batch_api_matches_single_calls():
    env = generate(3)
    rng = np.random.default_rng(5)
    states = [
        env.random_state(rng, robot=int(rng.integers(env.n_locations + 1))) for _ in range(12)
    ]
    states.append(
        State(tuple(-1 if i == 0 else loc for i, loc in enumerate(states[0].blocks)), 2, 0)
    )
    goals = [t.goal() for t, _ in env.tasks] + [env.state_goal(states[1])]
    native = NativePlanner()
    single = np.array([[native.solve(env, s, g).cost for g in goals] for s in states])
    m1 = cost_matrix(env, states, goals)
    assert m1.dtype == np.int64 and m1.shape == (len(states), len(goals))
    assert (m1 == single).all()
    assert (cost_matrix(env, states, goals, threads=2) == single).all()
    arr = np.array([s.blocks for s in states])
    robots = np.array([s.robot for s in states])
    assert (cost_matrix(env, arr, goals, robot=robots) == single).all()
    assert (solve_many_tasks(env, states[4], goals) == single[4]).all()
    assert (solve_many_states(env, states, goals[2]) == single[:, 2]).all()
    assert cost_matrix(env, [], goals).shape == (0, len(goals))
    assert cost_matrix(env, states, []).shape == (len(states), 0)


def test_trivial_and_held_cases():
    env = generate(1)
    native = NativePlanner()
    s = env.initial_state
    already = env.state_goal(s)
    r = native.solve(env, s, already)
    assert r.status is Status.SOLVED and r.cost == 0 and r.actions == ()
    held = State(tuple(-1 if i == 0 else loc for i, loc in enumerate(s.blocks)), s.robot, 0)
    other = Goal(
        (("in-region", env.blocks[1].name, env.regions[env.locations[s.blocks[1]].region].name),)
    )
    assert native.solve(env, held, other).cost == 0  # goal holds while holding A
    r = native.solve(env, held, Goal(other.atoms + (("hand-empty",),)))
    assert r.cost > 0 and r.actions[-1][0] == "place"
    assert validate(env, held, r.actions, Goal(other.atoms + (("hand-empty",),))).cost == r.cost


def test_unsolvable_when_no_location_is_free():
    env = generate(2)
    n_loc = env.n_locations
    extra = tuple(Block(f"Z{i}", "white") for i in range(n_loc - len(env.blocks)))
    full = dataclasses.replace(env, blocks=env.blocks + extra, memo={})
    state = State(tuple(range(n_loc)), full.start_place)
    goal = full.state_goal(
        {full.blocks[0].name: full.place_names[1], full.blocks[1].name: full.place_names[0]}
    )
    assert NativePlanner().solve(full, state, goal).status is Status.UNSOLVABLE
    assert MacroPlanner().solve(full, state, goal).status is Status.UNSOLVABLE
    assert cost_matrix(full, [state], [goal])[0, 0] == -1


def test_bad_input_raises(env):
    native = NativePlanner()
    s = env.initial_state
    goal = env.tasks[0][0].goal()
    dup = State((s.blocks[1],) + s.blocks[1:], s.robot)
    for bad_state in (
        dup,
        State(s.blocks[:-1], s.robot),
        State(s.blocks, 99),
        State(s.blocks, s.robot, 0),
    ):
        with pytest.raises(AntplanError):
            native.solve(env, bad_state, goal)
        with pytest.raises(AntplanError):
            cost_matrix(env, [bad_state], [goal])
    red = env.regions[0]
    too_many = Goal(
        tuple(("in-region", b.name, red.name) for b in env.blocks[: len(red.locations) + 1])
    )
    for bad_goal in (
        Goal((("at", "A", "nowhere"),)),
        Goal((("in-region", "A", "mauve"),)),
        too_many,
    ):
        with pytest.raises(AntplanError):
            native.solve(env, s, bad_goal)
    with pytest.raises(AntplanError):
        cost_matrix(env, np.zeros((2, 3), dtype=np.int64), [goal])
    with pytest.raises(AntplanError):
        cost_matrix(env, [s], [goal], threads=0)


FUZZ = Path(__file__).with_name("native_fuzz.py")


@pytest.mark.parametrize("seed", [0, 1])
def test_fuzz_binding_never_crashes(seed):
    """Random malformed input: always a Python exception, never a crash (run in a subprocess)."""
    proc = subprocess.run(
        [sys.executable, str(FUZZ), str(seed)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    ok, raised, solved = proc.stdout.split()
    assert ok == "ok" and int(raised) > 500 and int(solved) > 0


def test_large_environment_uses_wide_keys():
    """24 locations, 9 named blocks + 12 others: the state needs a 128-bit key."""
    cfg = WorldConfig(
        locations_per_region=(4, 4),
        extra_regions=(3, 3),
        white_locations=(4, 4),
        free_locations=(3, 3),
        size=500.0,
    )
    env = generate(1, cfg)
    assert env.n_locations == 24
    native, python = NativePlanner(), MacroPlanner()
    rng = np.random.default_rng(0)
    for _ in range(8):
        state = env.random_state(rng)
        target = state
        for _ in range(2):
            target = _random_macro(env, target, rng)
        named = rng.choice(len(env.blocks), size=9, replace=False)
        goal = env.state_goal(
            {env.blocks[int(b)].name: env.place_names[target.blocks[int(b)]] for b in named}
        )
        got = native.solve(env, state, goal)
        assert got.cost == python.solve(env, state, goal).cost
        assert validate(env, state, got.actions, goal).cost == got.cost
