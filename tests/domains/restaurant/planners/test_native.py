"""The restaurant's native planner against the pure-Python reference and Fast Downward.

Problems: datagen's start states (``env.sample_states``), the same after a random walk (held
objects, water in cups and jars, coffee, a wet tank, the transients), every task family, and
exact state goals (``env.state_goal`` of a nearby state); "suffix" problems start part-way
along an optimal plan, so that the slow oracles finish. Every native plan is replayed.
"""

from __future__ import annotations

import dataclasses
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal, Status
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.planners.native import NativePlanner, compile_env, state_row
from antplan.domains.restaurant.planners.reference import ReferencePlanner
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.planning import cost_matrix, solve_many
from antplan.planning.fast_downward import LMCUT, FastDownward
from antplan.planning.simulate import simulate
from markers import requires_fd
from planner_helpers import replayed_cost, walk

DOMAIN = get_domain("restaurant")


@pytest.fixture(scope="module")
def native():
    return NativePlanner()


def start_states(env, rng: np.random.Generator, n: int) -> list[State]:
    """Datagen's states, every other one walked a little (held objects, water, coffee...)."""
    states = env.sample_states(n)
    return [s if i % 2 == 0 else walk(env, s, rng, int(rng.integers(1, 12))) for i, s in
            enumerate(states)]  # fmt: skip


def exact_goal(env, native, state: State, rng: np.random.Generator) -> Goal:
    """The exact goal of a nearby state: a random task's optimal end, or a short walk."""
    if rng.random() < 0.5:
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        plan = native.solve(env, state, task.goal())
        if plan.solved:
            return env.state_goal(simulate(env, state, plan.actions).end)
    return env.state_goal(walk(env, state, rng, int(rng.integers(1, 6))))


def suffix(env, native, state: State, goal: Goal, budget: int) -> State:
    """The first state along an optimal plan from which at most ``budget`` remains."""
    plan = native.solve(env, state, goal)
    if not plan.solved:
        return state
    trace = simulate(env, state, plan.actions)
    rest = plan.cost
    for s, action in zip(trace.states, (*plan.actions, None), strict=True):
        if rest <= budget or action is None:
            return s
        rest -= env.apply(s, action)[1]
    return trace.end


def problems(native, seed: int, n_envs: int, n_states: int, budget: int | None, exact: int):
    """(env, state, goal, kind) for every task and ``exact`` exact goals per start state;
    with ``budget``, each start moved along its optimal plan to at most that cost to go."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0xAB]))
    out = []
    for e in range(n_envs):
        env = DOMAIN.generate(seed * 100 + e)
        for s in start_states(env, rng, n_states):
            goals = [(t.goal(), str(t).split()[0]) for t, _ in env.tasks]
            goals += [(exact_goal(env, native, s, rng), "exact") for _ in range(exact)]
            for goal, kind in goals:
                start = s if budget is None else suffix(env, native, s, goal, budget)
                out.append((env, start, goal, kind))
    return out


def check_plan(env, native, state, goal) -> int:
    """Solve, replay the plan in the simulator, return the cost (-1 unsolvable)."""
    return replayed_cost(native, env, state, goal)


def test_matches_reference_on_small_problems(native):
    probs = problems(native, seed=1, n_envs=2, n_states=2, budget=450, exact=3)
    ref = ReferencePlanner(max_nodes=5000)
    checked = 0
    for env, state, goal, kind in probs:
        want = ref.solve(env, state, goal)
        if want.status is Status.OUT_OF_MEMORY:
            continue
        got = check_plan(env, native, state, goal)
        assert got == (want.cost if want.solved else -1), (kind, str(goal), state)
        checked += 1
    assert checked >= 150


def test_plans_replay_and_batches_agree(native):
    probs = problems(native, seed=2, n_envs=2, n_states=4, budget=None, exact=2)
    by_start: dict = {}
    for env, state, goal, _ in probs:
        by_start.setdefault((env.seed, state), (env, state, []))[2].append(goal)
    threaded = NativePlanner(threads=2)
    for env, state, goals in by_start.values():
        one = np.array([check_plan(env, native, state, g) for g in goals])
        assert (solve_many(native, env, state, goals) == one).all()
        assert (threaded.solve_many(env, state, goals) == one).all()
    env = probs[0][0]
    states = list(dict.fromkeys(s for e, s, _, _ in probs if e is env))
    goals = [t.goal() for t, _ in env.tasks]
    mat = cost_matrix(threaded, env, states, goals)
    assert mat.shape == (len(states), len(goals)) and mat.dtype == np.int64
    for i, s in enumerate(states):
        assert (mat[i] == [native.cost(env, s, g) for g in goals]).all()


def test_heuristic_is_admissible_along_optimal_plans(native):
    probs = problems(native, seed=3, n_envs=2, n_states=4, budget=None, exact=2)
    for env, state, goal, kind in probs:
        r = native.solve(env, state, goal)
        if not r.solved:
            continue
        trace = simulate(env, state, r.actions)
        rest = r.cost
        for s, action in zip(trace.states, (*r.actions, None), strict=True):
            h = native.heuristic(env, s, goal)
            assert 0 <= h <= rest, (kind, str(goal), s, h, rest)
            if action is not None:
                rest -= env.apply(s, action)[1]
        assert native.heuristic(env, trace.end, goal) == 0


def test_irreversible_coffee_makes_goals_unsolvable(native):
    env = DOMAIN.generate(5)
    where = list(env.sample_states(1)[0].where)
    cup = m.OBJECT_INDEX["cup1"]
    state = State(tuple(where), m.COUNTERTOP, -1, 1 << cup, 0, 1 << cup, False)
    for goal in (
        Goal((("has-water", "cup1"), ("hand-free",))),
        Goal((("empty", "cup1"),)),
        Goal((("clean", "cup1"), ("dirty", "mug1"), ("empty", "mug1"))),
    ):
        assert native.solve(env, state, goal).status is Status.UNSOLVABLE
        assert native.cost(env, state, goal) == -1
    # washing keeps the coffee: clean and has-coffee together are reachable
    assert native.cost(env, state, Goal((("clean", "cup1"), ("has-coffee", "cup1")))) > 0


def test_machine_dry_needs_a_cup_that_may_keep_coffee(native):
    env = DOMAIN.generate(6)
    s = env.sample_states(1)[0]
    wet = State(s.where, s.robot, -1, 0, 0, 0, True)
    empty_all = [("empty", m.OBJECTS[o]) for o in m.bits(m.DRINKWARE)]
    assert native.cost(env, wet, Goal((("machine-dry",), *empty_all))) == -1
    plan = native.solve(env, wet, Goal((("machine-dry",), *empty_all[1:])))
    assert plan.solved and ("make-coffee", m.OBJECTS[m.bits(m.DRINKWARE)[0]]) in plan.actions


def test_resource_limits_and_options(native):
    """A search stops at its memory or time limit (never at a node count), and says which."""
    env = DOMAIN.generate(7)
    s = env.sample_states(1)[0]
    where = tuple((o * 5) % 13 for o in range(m.N_OBJECTS))
    goal = env.state_goal(dataclasses.replace(s, where=where, dirty=0))  # all move, washed
    r = native.solve(env, s, goal)
    # a search beyond the 1 MB of the limit below
    assert r.solved and r.stats["expanded"] > 256 and r.stats["peak_bytes"] > 1 << 20
    r = NativePlanner(memory_limit_mb=1).solve(env, s, goal)
    assert r.status is Status.OUT_OF_MEMORY and r.stats["message"] == (
        "native planner: memory limit (1 MB) reached"
    )
    assert r.stats["peak_bytes"] <= 1 << 20
    r = NativePlanner(time_limit=1e-9).solve(env, s, goal)
    assert r.status is Status.TIMEOUT and "time limit (1e-09 s)" in r.stats["message"]
    for planner in (NativePlanner(memory_limit_mb=1), NativePlanner(time_limit=1e-9)):
        with pytest.raises(AntplanError, match=r"^native planner: (memory|time) limit .* reached"):
            planner.solve_many(env, s, [env.tasks[0][0].goal(), goal])
        with pytest.raises(AntplanError, match="limit"):
            planner.cost(env, s, goal)
    assert NativePlanner(memory_limit_mb=1).cost(env, s, env.tasks[0][0].goal()) >= 0
    for bad in ({"memory_limit_mb": 0}, {"threads": 0}, {"threads": 2.5},
                {"memory_limit_mb": True}, {"time_limit": 0}, {"time_limit": "1"}):  # fmt: skip
        with pytest.raises(AntplanError, match="native option"):
            NativePlanner(**bad)


def test_bad_input_is_rejected(native):
    env = DOMAIN.generate(8)
    s = env.sample_states(1)[0]
    goal = env.tasks[0][0].goal()
    bad_states = (
        State(s.where[:-1]),
        State((*s.where[:-1], 13), s.robot),
        State(s.where, s.robot, 3),
        State(s.where, s.robot, -1, 1 << m.OBJECT_INDEX["bread"]),
    )
    for bad in bad_states:
        with pytest.raises(AntplanError, match="state"):
            native.solve(env, bad, goal)
        with pytest.raises(AntplanError):
            native.cost_matrix(env, [s, bad], [goal])
    with pytest.raises(AntplanError, match="State"):
        native.solve(env, s.where, goal)
    with pytest.raises(AntplanError, match="Goal"):
        native.solve(env, s, "serve-water cup1 servingtable1")
    with pytest.raises(AntplanError):
        native.solve(env, s, Goal((("at", "cup9", "fountain"),)))
    with pytest.raises(AntplanError):
        native.solve(env, s, Goal((("clean", "cup1"), ("dirty", "cup1"))))


def test_binding_validates_its_arrays():
    from antplan import _restaurant

    env = DOMAIN.generate(9)
    prob = compile_env(env)
    other = _restaurant.Problem(np.ascontiguousarray(env.move_cost, dtype=np.int64))
    at = np.full(12, -1, dtype=np.int32)
    goal = prob.goal(at, True, 0, 0, 0, 0, 0, 0, False, False, -1)
    row = state_row(env.sample_states(1)[0])
    with pytest.raises(ValueError, match="20 integers"):
        prob.solve(row[:-1], goal)
    with pytest.raises(ValueError, match="different environment"):
        other.solve(row, goal)
    with pytest.raises(ValueError, match="columns"):
        prob.costs(np.zeros((2, 19), dtype=np.int32), [goal])
    with pytest.raises(ValueError, match="at"):
        prob.goal(np.full(11, -1, dtype=np.int32), True, 0, 0, 0, 0, 0, 0, False, False, -1)
    with pytest.raises(ValueError, match="mask"):
        prob.goal(at, True, 1 << 12, 0, 0, 0, 0, 0, False, False, -1)
    cost = np.array(env.move_cost, dtype=np.int64)
    cost[0, 1] = cost[1, 0] = cost[0, 2] + cost[2, 1] + 1
    with pytest.raises(ValueError, match="metric"):
        _restaurant.Problem(cost)
    with pytest.raises(ValueError, match="14 x 14"):
        _restaurant.Problem(np.zeros((13, 13), dtype=np.int64))


# -- move costs at the env reader's bound -------------------------------------------------------
def _scaled_env_file(tmp_path, per_move: int | None) -> tuple:
    """Map 20005 with every move cost ``per_move``, or (None) its grid costs scaled so that
    the largest is at most 10^9 (``MAX_MOVE_COST``, the most an env file may hold); read back
    from JSON."""
    from antplan.domains.restaurant.world import MAX_MOVE_COST, Env

    env = DOMAIN.generate(20005, DOMAIN.default_config())
    data = env.to_json()
    cost = np.array(data["move_cost"], dtype=np.int64)
    scaled = cost * (MAX_MOVE_COST // cost.max())
    data["move_cost"] = (scaled if per_move is None else np.where(cost > 0, per_move, 0)).tolist()
    path = tmp_path / f"moves-{per_move}.json"
    path.write_text(json.dumps(data))
    return path, Env.from_json(data)


@pytest.mark.parametrize("per_move", [10**9, None])
def test_move_costs_at_the_bound_are_solved_exactly(tmp_path, native, per_move):
    """64-bit sums: plans of several 10^9 moves cost beyond 32 bits (the int32 tables of the
    first planner made such plans unsolvable); the reduced reference (Python integers) agrees."""
    _, env = _scaled_env_file(tmp_path, per_move)
    reference = ReferencePlanner(max_nodes=40_000, reduce=True)
    state, costs = State((m.TABLES[0],) * m.N_OBJECTS, m.START), []
    for name in ("serve-water cup1 servingtable2", "clear servingtable1", "place bowl1 dishshelf"):
        goal = Task.parse(name).goal()
        want = reference.solve(env, state, goal)
        assert want.solved and check_plan(env, native, state, goal) == want.cost
        costs.append(want.cost)
    assert max(costs) > 2**31  # beyond int32


def test_issue_24_serve_fruit_at_the_bound(tmp_path, capsys):
    """Issue 24: ``antplan plan`` on map 20005 with every move 10^9 said "unsolvable" for
    serve-fruit servingtable3, and solved it at 3 x 10^8. With every move M (far above the sum
    of any plan's other actions) the optimal plan makes the fewest moves n, then the cheapest
    actions a, so its cost is n M + a with the same n and a for both."""
    from antplan import cli

    costs = []
    for per_move in (3 * 10**8, 10**9):
        path, _ = _scaled_env_file(tmp_path, per_move)
        argv = ["plan", str(path), "--task", "serve-fruit servingtable3", "--backend", "native"]
        assert cli.main([*argv, "--json"]) == 0
        costs.append(json.loads(capsys.readouterr().out)["cost"])
    moves, rest = divmod(costs[1] - costs[0], 10**9 - 3 * 10**8)
    assert rest == 0 and moves > 0 and 0 < costs[1] - moves * 10**9 < 10**6


@pytest.mark.fd
@requires_fd
def test_fast_downward_names_move_costs_too_large_for_it(tmp_path, capsys):
    from antplan import cli

    path, _ = _scaled_env_file(tmp_path, 10**9)
    argv = ["plan", str(path), "--task", "serve-fruit servingtable3", "--backend", "fd"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "antplan: error: environment 20005: move costs too large for Fast Downward (largest "
        "1,000,000,000;"
    )


# LM-cut is fast near the goal and on crowded clear tasks but times out on some recipes; the
# max with iPDB (admissible too) solves those within seconds (benchmarks/planner_speed.py).
PORTFOLIO = "astar(max([lmcut(),ipdb()]))"


def _oracle(env, state, goal, searches, time_limit: float) -> int | None:
    """FD's optimal cost with the first search that finishes, else the reference's."""
    for search in searches:
        r = FastDownward(search=search, time_limit=time_limit).solve(env, state, goal)
        if r.status not in (Status.TIMEOUT, Status.OUT_OF_MEMORY):
            break
    else:
        r = ReferencePlanner(max_nodes=20_000).solve(env, state, goal)
    if r.status is Status.UNSOLVABLE:
        return -1
    return r.cost if r.solved else None


KINDS = {"serve-water", "serve-coffee", "serve-sandwich", "serve-fruit", "clean", "clear",
         "place", "exact"}  # fmt: skip


def _hard(probs: list) -> list:
    """The problems whose goal does not hold at the start (a goal that holds costs 0: every
    action costs > 0, so ``env.satisfies`` is the oracle of the others)."""
    return [p for p in probs if not p[0].satisfies(p[1], p[2])]


def _compare_with_fd(native, probs, searches, time_limit: float) -> int:
    """Native costs equal the oracle's; returns how many problems Fast Downward checked."""
    hard = _hard(probs)
    for env, state, goal, _ in probs:
        if env.satisfies(state, goal):
            assert check_plan(env, native, state, goal) == 0
    with ThreadPoolExecutor(2) as pool:
        want = list(pool.map(lambda p: _oracle(*p[:3], searches, time_limit), hard))
    for (env, state, goal, kind), w in zip(hard, want, strict=True):
        assert w is not None, (kind, str(goal))
        assert check_plan(env, native, state, goal) == w, (kind, str(goal), state)
    return len(hard)


FD_PARTS = 4
"""The default check's problems in four tests (every fourth problem), so that a parallel run
(docs/testing.md) spreads them over its workers instead of ending on one."""


@pytest.fixture(scope="module")
def fd_problems(native):
    return problems(native, seed=4, n_envs=2, n_states=2, budget=650, exact=4)


def test_the_fast_downward_problems_cover_every_family_held_and_dirty_objects(fd_problems):
    assert sum(1 for _, s, _, _ in fd_problems if s.held >= 0) >= 10
    assert sum(1 for _, s, _, _ in fd_problems if s.dirty) >= 50
    hard = _hard(fd_problems)
    assert len(hard) >= 150 and {kind for *_, kind in hard} >= KINDS


@pytest.mark.fd
@requires_fd
@pytest.mark.parametrize("part", range(FD_PARTS))
def test_matches_fast_downward(native, fd_problems, part):
    _compare_with_fd(native, fd_problems[part::FD_PARTS], (LMCUT, PORTFOLIO), time_limit=20)


SLOW_ENVS = 10
"""The slow check's environments (seeds 500-509): one test per environment, about 200
problems each (2,028 in all), so that the check can be run, and resumed, piece by piece:
``pytest -m slow tests/domains/restaurant/planners/test_native.py -k many`` runs all ten
(about 2.5 hours on 2 cores: the portfolio's median is seconds on exact goals),
``-k "many and 3"`` one."""


@pytest.fixture(scope="module")
def slow_problems(native):
    return problems(native, seed=5, n_envs=SLOW_ENVS, n_states=5, budget=None, exact=9)


@pytest.mark.slow
@pytest.mark.fd
@requires_fd
@pytest.mark.parametrize("env_index", range(SLOW_ENVS))
def test_matches_fast_downward_many(native, slow_problems, env_index):
    seed = 5 * 100 + env_index
    probs = [p for p in slow_problems if p[0].seed == seed]
    # the portfolio first: LM-cut alone spends its whole limit on some fruit bowls (a first
    # run with LM-cut first reached problem 700 of 2,028 in 50 minutes); LM-cut is the
    # fallback for the crowded clear tasks, the reference the last resort
    assert {kind for *_, kind in _hard(probs)} >= KINDS
    assert _compare_with_fd(native, probs, (PORTFOLIO, LMCUT), time_limit=300) >= 190
