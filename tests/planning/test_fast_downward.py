"""Fast Downward backend: plans replayed in the simulator, hmax = LM-cut, exit codes (issue 2)."""

import os

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.planning import Goal, Status
from antplan.planning import fast_downward as fdm
from antplan.planning.fast_downward import HMAX, LMCUT, FastDownward, parse_plan
from antplan.planning.simulate import validate
from markers import requires_fd

N_PROBLEMS = 20


def random_problems(envs, n, seed):
    """``n`` random (env, state, task) problems: random placement, random robot place."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        env = envs[k % len(envs)]
        state = env.random_state(rng, robot=int(rng.integers(env.n_locations + 1)))
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        out.append((env, state, task))
    return out


@pytest.fixture(scope="module")
def solved(envs):
    planner = FastDownward(HMAX)
    problems = random_problems(envs, N_PROBLEMS, seed=2)
    return [
        (env, state, task, planner.solve(env, state, task.goal())) for env, state, task in problems
    ]


@pytest.mark.fd
def test_plans_replay_with_equal_cost(solved, greedy):
    assert len(solved) >= N_PROBLEMS
    for env, state, task, result in solved:
        assert result.status is Status.SOLVED, result.stats
        trace = validate(env, state, result.actions, task.goal())
        assert trace.cost == result.cost
        # Optimal, so never worse than a constructed plan from the same state (state.held == -1).
        greedy_actions, _ = greedy(env, state, task)
        assert result.cost <= validate(env, state, greedy_actions, task.goal()).cost
        assert result.stats["seconds"] > 0
        assert isinstance(result.stats["expanded"], int)


@pytest.mark.fd
def test_actions_use_the_environments_names(solved):
    for env, _, _, result in solved[:10]:
        names = {b.name for b in env.blocks} | set(env.place_names) | {r.name for r in env.regions}
        for action in result.actions:
            assert action[0] in ("move", "pick", "place")
            assert set(action[1:]) <= names


@pytest.mark.fd
def test_hmax_and_lmcut_agree(solved):
    lmcut = FastDownward(LMCUT)
    # Five problems whose plans move at least two blocks, the cheapest of those to search.
    multi = [p for p in solved if len(p[3].actions) >= 8]
    chosen = sorted(multi, key=lambda p: p[3].stats["expanded"])[:5]
    assert len(chosen) == 5
    for env, state, task, hmax_result in chosen:
        result = lmcut.solve(env, state, task.goal())
        assert result.status is Status.SOLVED
        assert result.cost == hmax_result.cost
        validate(env, state, result.actions, task.goal())


@pytest.mark.fd
def test_exact_goal_state(env):
    from antplan.domains.blockworld import State

    # Block 0 into a free location, block 1 into block 0's old place (a full-state goal).
    s = env.initial_state
    free = next(loc for loc in range(env.n_locations) if loc not in s.blocks)
    target = State((free, s.blocks[0]) + s.blocks[2:], s.robot)
    goal = env.state_goal(target)
    assert len(goal.atoms) == len(env.blocks)
    result = FastDownward().solve(env, env.initial_state, goal)
    trace = validate(env, env.initial_state, result.actions, goal)
    assert trace.cost == result.cost and trace.end.blocks == target.blocks


@pytest.mark.fd
def test_keep_pddl(env, tmp_path):
    task = env.tasks[0][0]
    result = FastDownward(keep_pddl=tmp_path / "kept").solve(env, env.initial_state, task.goal())
    kept = tmp_path / "kept"
    assert (kept / "domain.pddl").read_text() == env.pddl_domain()
    assert (kept / "problem.pddl").read_text() == env.pddl_problem(env.initial_state, task.goal())
    assert parse_plan((kept / "sas_plan").read_text(), {"c": "C"})[1] == result.cost
    assert "Solution found" in (kept / "fd.log").read_text()


class TinyEnv:
    """A three-fact PDDL environment: goal (r) is unreachable, or needs a conditional effect."""

    def __init__(self, conditional: bool = False):
        self.conditional = conditional

    def pddl_domain(self):
        second = "(and (p) (when (p) (r)))" if self.conditional else "(p)"
        return (
            "(define (domain tiny) (:requirements :strips :conditional-effects)"
            " (:predicates (p) (q) (r))"
            " (:action a :parameters () :precondition (p) :effect (and (q) (not (p))))"
            f" (:action b :parameters () :precondition (q) :effect {second}))"
        )

    def pddl_problem(self, state, goal):
        return "(define (problem t) (:domain tiny) (:init (p)) (:goal (and (r))))"


@pytest.mark.fd
def test_unsolvable():
    result = FastDownward().solve(TinyEnv(), None, Goal((("r",),)))
    assert result.status is Status.UNSOLVABLE
    assert result.stats["returncode"] in (10, 11)


@pytest.mark.fd
def test_unsupported():
    result = FastDownward(LMCUT).solve(TinyEnv(conditional=True), None, Goal((("r",),)))
    assert result.status is Status.UNSUPPORTED, result.stats
    assert "Fast Downward" in result.stats["message"]


@pytest.mark.fd
def test_bad_search_string(env):
    result = FastDownward("astar(nosuch())").solve(env, env.initial_state, env.tasks[0][0].goal())
    assert result.status is Status.ERROR
    assert "nosuch" in result.stats["message"]


@pytest.mark.fd
def test_timeout_kills_the_call(env):
    task = max((t for t, _ in env.tasks), key=lambda t: len(t.directives))
    result = FastDownward(time_limit=0.05).solve(env, env.initial_state, task.goal())
    assert result.status is Status.TIMEOUT


def test_missing_driver(monkeypatch, tmp_path):
    monkeypatch.setenv(fdm.DRIVER_ENV_VAR, str(tmp_path / "missing" / "fast-downward.py"))
    with pytest.raises(AntplanError, match="not found.*missing"):
        FastDownward()


@requires_fd
def test_driver_override(monkeypatch):
    real = fdm.find_driver()
    monkeypatch.setenv(fdm.DRIVER_ENV_VAR, str(real))
    assert FastDownward().driver == real


@pytest.mark.parametrize(
    "code, status",
    [
        (0, Status.SOLVED),
        (10, Status.UNSOLVABLE),
        (11, Status.UNSOLVABLE),
        (12, Status.UNSOLVABLE),
        (20, Status.OUT_OF_MEMORY),
        (22, Status.OUT_OF_MEMORY),
        (21, Status.TIMEOUT),
        (23, Status.TIMEOUT),
        (24, Status.TIMEOUT),
        (-9, Status.TIMEOUT),
        (34, Status.UNSUPPORTED),
        (37, Status.UNSUPPORTED),
        (30, Status.ERROR),
        (33, Status.ERROR),
        (36, Status.ERROR),
        (99, Status.ERROR),
    ],
)
def test_exit_codes(code, status):
    assert fdm._status(code) is status


def test_parse_plan():
    text = "(move start red_0)\n(pick a red_0 red)\n; cost = 347 (general cost)\n"
    actions, cost = parse_plan(text, {"a": "A", "red_0": "red_0"})
    assert actions == (("move", "start", "red_0"), ("pick", "A", "red_0", "red"))
    assert cost == 347
    with pytest.raises(AntplanError, match="cost"):
        parse_plan("(move a b)\n")
    with pytest.raises(AntplanError, match="unexpected line"):
        parse_plan("move a b\n; cost = 1 (general cost)\n")


@pytest.mark.parametrize("kw", [{"search": ""}, {"time_limit": 0}, {"memory_limit_mb": 1}])
def test_bad_options(kw):
    with pytest.raises(AntplanError):
        FastDownward(**kw)


@pytest.mark.fd
def test_temp_dirs_are_removed(env, tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    FastDownward().solve(env, env.initial_state, env.tasks[0][0].goal())
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
@pytest.mark.fd
def test_many_random_problems(envs, greedy):
    planner, lmcut = FastDownward(HMAX), FastDownward(LMCUT)
    compared = 0
    for env, state, task in random_problems(envs, 200, seed=7):
        result = planner.solve(env, state, task.goal())
        assert result.status is Status.SOLVED, result.stats
        assert validate(env, state, result.actions, task.goal()).cost == result.cost
        # LM-cut is slower per state here; a few problems needing >1e5 hmax expansions
        # take it minutes, so compare on the others.
        if result.stats["expanded"] < 100_000:
            assert lmcut.solve(env, state, task.goal()).cost == result.cost
            compared += 1
    assert compared >= 150


@pytest.mark.fd
def test_from_a_state_holding_a_block(env):
    from antplan.domains.blockworld import State

    s = env.initial_state
    held = State((-1,) + s.blocks[1:], s.blocks[0], 0)  # the robot holds A where A was
    here = env.locations[s.blocks[0]].region
    region = next(r.name for i, r in enumerate(env.regions) if i != here)
    goal = Goal((("in-region", env.blocks[0].name, region),))
    result = FastDownward().solve(env, held, goal)
    assert result.status is Status.SOLVED
    trace = validate(env, held, result.actions, goal)
    assert trace.cost == result.cost and trace.end.held == -1
    assert all(a[0] != "pick" or a[1] != env.blocks[0].name for a in result.actions[:1])


def test_costs_beyond_32_bits_are_refused_by_name():
    """Fast Downward adds costs in 32 bits: a problem whose action costs could overflow is
    refused before it runs, naming the reason, rather than solved at a wrapped cost."""
    env = type("E", (), {"seed": 7})()
    domain = "(:action pick :effect (increase (total-cost) 100))"
    ok = f"(:init (= (move-cost a b) {fdm.MAX_ACTION_COST}) (= (total-cost) 0))"
    fdm.check_costs(env, domain, ok)
    big = f"(:init (= (move-cost a b) {fdm.MAX_ACTION_COST + 1}))"
    with pytest.raises(AntplanError, match=r"^environment 7: move costs too large for Fast Down"):
        fdm.check_costs(env, domain, big)
    with pytest.raises(AntplanError, match="largest 3,000,000,000"):
        fdm.check_costs(env, "(increase (total-cost) 3000000000)", ok)
