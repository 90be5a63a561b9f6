"""The native exact planner: C++ A* over pick-and-place macro steps (``antplan._native``).

:class:`NativePlanner` (registry name ``native``) solves the blockworld PDDL task optimally: the
same costs as Fast Downward's ``astar(hmax())``, about four orders of magnitude faster (see
docs/native-planner.md for the optimality argument and benchmarks/planner_speed.py). The batch
functions are the inner loops of the anticipatory cost V_AP (paper Eq. 3):

* :func:`cost_matrix` ``(env, states, goals, threads=1) -> (N, T) int64`` (-1 where unsolvable),
* :func:`solve_many_tasks` ``(env, state, goals) -> (T,)``: the task costs of one state,
* :func:`solve_many_states` ``(env, states, goal) -> (N,)``.

They release the GIL and may split the work over ``threads`` C++ threads. ``states`` is a
sequence of :class:`State` or, faster, an ``(N, n_blocks)`` integer array of block locations
(``-1`` marks the held block) with ``robot=`` a place index or an ``(N,)`` array (default: the
start place). The compiled environment and goals are cached in ``env.memo``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from antplan.core.domain import Waypoint
from antplan.core.errors import AntplanError
from antplan.core.types import Capability, Goal, PlanResult, Status
from antplan.domains.blockworld.planners.macro import expand_macros
from antplan.domains.blockworld.world import Env, State

REBUILD_HINT = (
    "rebuild it: pip install --force-reinstall --no-deps . (developers: pip install -e .)"
)
ABI_VERSION = 2

try:
    from antplan import _native
except ImportError as _exc:  # pragma: no cover - exercised only without a build
    _native = None
    _IMPORT_ERROR = str(_exc)
else:
    _IMPORT_ERROR = ""
    if not hasattr(_native, "Problem"):
        _IMPORT_ERROR = "antplan._native is an old placeholder build without the planner"
        _native = None
    elif _native.abi_version() != ABI_VERSION:  # pragma: no cover - a stale build
        _IMPORT_ERROR = f"antplan._native has ABI {_native.abi_version()}, expected {ABI_VERSION}"
        _native = None

_PROBLEM_KEY = "native.problem"
_GOALS_KEY = "native.goals"
_MAX_CACHED_GOALS = 20_000
_MAX_COST = 1 << 40


def native_module():
    """The extension module, or :class:`AntplanError` saying how to rebuild it."""
    if _native is None:
        raise AntplanError(
            f"the native planner extension antplan._native is not available ({_IMPORT_ERROR}); "
            + REBUILD_HINT
        )
    return _native


def compile_env(env: Env):
    """The environment compiled for the C++ planner (validated; cached in ``env.memo``)."""
    prob = env.memo.get(_PROBLEM_KEY)
    if prob is not None:
        return prob
    mod = native_module()
    n_places = env.n_locations + 1
    cost = np.asarray(env.move_cost)
    if cost.shape != (n_places, n_places):
        raise AntplanError(
            f"move_cost: expected a {n_places} x {n_places} matrix, got shape {cost.shape}"
        )
    if not (np.issubdtype(cost.dtype, np.integer) or np.issubdtype(cost.dtype, np.floating)):
        raise AntplanError(f"move_cost: expected integers, got dtype {cost.dtype}")
    if not np.isfinite(cost).all() or (cost < 0).any() or (cost > _MAX_COST).any():
        raise AntplanError("move_cost: entries must be finite integers in [0, 2^40]")
    if np.issubdtype(cost.dtype, np.floating) and (cost != np.round(cost)).any():
        raise AntplanError("move_cost: entries must be integers")
    pick_place = env.config.pick_place_cost
    if not isinstance(pick_place, (int, np.integer)) or not 0 <= pick_place <= _MAX_COST:
        raise AntplanError(f"pick_place_cost: expected an integer in [0, 2^40], got {pick_place!r}")
    regions = np.array([loc.region for loc in env.locations], dtype=np.int32)
    try:
        prob = mod.Problem(
            np.ascontiguousarray(cost, dtype=np.int64),
            regions,
            len(env.regions),
            len(env.blocks),
            int(pick_place),
        )
    except (ValueError, TypeError) as exc:
        raise AntplanError(f"environment {env.seed}: {exc}") from None
    env.memo[_PROBLEM_KEY] = prob
    return prob


def goal_arrays(env: Env, goal: Goal) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per block its goal region and exact goal location (``-1`` = none), and hand-empty."""
    spec = env.goal_spec(goal)
    n = len(env.blocks)
    region = np.full(n, -1, dtype=np.int32)
    loc = np.full(n, -1, dtype=np.int32)
    for b, r in spec.region.items():
        region[b] = r
    for b, at in spec.at.items():
        loc[b] = at
    return region, loc, spec.hand_empty


def compile_goal(env: Env, goal: Goal):
    """The goal compiled for the C++ planner (checked by ``env.goal_spec``; cached)."""
    if not isinstance(goal, Goal):
        raise AntplanError(f"goal: expected a Goal, got {type(goal).__name__}")
    goals = env.memo.setdefault(_GOALS_KEY, {})
    handle = goals.get(goal)
    if handle is None:
        prob = compile_env(env)
        region, loc, hand_empty = goal_arrays(env, goal)
        try:
            handle = prob.goal(region, loc, hand_empty)
        except ValueError as exc:
            raise AntplanError(f"goal {goal}: {exc}") from None
        if len(goals) >= _MAX_CACHED_GOALS:
            goals.clear()
        goals[goal] = handle
    return handle


def state_arrays(
    env: Env, states: Sequence[State] | np.ndarray, robot: int | np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(blocks (N, n) int32, robot (N,) int32, held (N,) int32)`` for a batch of states."""
    n = len(env.blocks)
    if isinstance(states, np.ndarray):
        if states.ndim != 2 or states.shape[1] != n:
            raise AntplanError(f"states: expected an (N, {n}) array, got shape {states.shape}")
        if not np.issubdtype(states.dtype, np.integer):
            raise AntplanError(f"states: expected an integer array, got dtype {states.dtype}")
        if states.size and (states.min() < -1 or states.max() >= env.n_locations):
            raise AntplanError(f"states: locations must be in [-1, {env.n_locations})")
        blocks = np.ascontiguousarray(states, dtype=np.int32)
        rob = env.start_place if robot is None else robot
        robots = np.broadcast_to(np.asarray(rob), (len(blocks),))
        if not np.issubdtype(robots.dtype, np.integer):
            raise AntplanError("robot: expected place indices")
        if len(robots) and (robots.min() < 0 or robots.max() > env.n_locations):
            raise AntplanError(f"robot: place indices must be in [0, {env.n_locations}]")
        robots = np.ascontiguousarray(robots, dtype=np.int32)
        is_held = blocks == -1
        if (is_held.sum(axis=1) > 1).any():
            raise AntplanError("states: at most one block per state can be held (-1)")
        held = np.where(is_held.any(axis=1), is_held.argmax(axis=1), -1).astype(np.int32)
        return blocks, robots, held
    if robot is not None:
        raise AntplanError("robot=: only with states given as an array")
    states = list(states)
    for s in states:
        if not isinstance(s, State):
            raise AntplanError(f"states: expected State objects, got {type(s).__name__}")
        if len(s.blocks) != n:
            raise AntplanError(f"state has {len(s.blocks)} blocks, environment has {n}")
    try:
        blocks = np.array([s.blocks for s in states], dtype=np.int64).reshape(len(states), n)
        robots = np.array([s.robot for s in states], dtype=np.int64)
        held = np.array([s.held for s in states], dtype=np.int64)
    except (OverflowError, TypeError, ValueError) as exc:
        raise AntplanError(f"states: expected integer locations ({exc})") from None
    if blocks.size and (blocks.min() < -1 or blocks.max() >= env.n_locations):
        raise AntplanError(f"state: block locations must be in [-1, {env.n_locations})")
    if len(states) and (robots.min() < 0 or robots.max() > env.n_locations):
        raise AntplanError(f"state: robot place must be in [0, {env.n_locations}]")
    if len(states) and (held.min() < -1 or held.max() >= n):
        raise AntplanError("state: held block out of range")
    return (
        np.ascontiguousarray(blocks, dtype=np.int32),
        robots.astype(np.int32),
        held.astype(np.int32),
    )


def cost_matrix(
    env: Env,
    states: Sequence[State] | np.ndarray,
    goals: Sequence[Goal],
    threads: int = 1,
    robot: int | np.ndarray | None = None,
) -> np.ndarray:
    """Optimal costs ``(len(states), len(goals))`` int64, -1 where unsolvable; GIL released.

    A goal that no state can satisfy (``env.check_goal`` fails) or a malformed state raises
    :class:`AntplanError`; ``threads`` C++ threads share the work.
    """
    if not isinstance(threads, (int, np.integer)) or not 1 <= threads <= 1024:
        raise AntplanError(f"threads: expected an integer in [1, 1024], got {threads!r}")
    prob = compile_env(env)
    handles = [compile_goal(env, g) for g in goals]
    blocks, robots, held = state_arrays(env, states, robot)
    try:
        out = prob.costs(blocks, robots, held, handles, int(threads))
    except ValueError as exc:
        raise AntplanError(str(exc)) from None
    if (out == -2).any():
        raise AntplanError(
            f"native planner: search node limit ({_native.DEFAULT_MAX_NODES}) exceeded"
        )
    return out


def solve_many_tasks(env: Env, state: State, goals: Sequence[Goal], threads: int = 1) -> np.ndarray:
    """Optimal costs ``(len(goals),)`` from one state: its task costs (V_AP's inner loop)."""
    return cost_matrix(env, [state], goals, threads)[0]


def solve_many_states(
    env: Env,
    states: Sequence[State] | np.ndarray,
    goal: Goal,
    threads: int = 1,
    robot: int | np.ndarray | None = None,
) -> np.ndarray:
    """Optimal costs ``(len(states),)`` of one goal from many states."""
    return cost_matrix(env, states, [goal], threads, robot)[:, 0]


def lower_bounds(env: Env, states: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
    """Admissible lower bounds of :func:`cost_matrix` (the search heuristic at each state, 0
    where a block is held): ``(len(states), len(goals))`` int64, no search."""
    prob = compile_env(env)
    handles = [compile_goal(env, g) for g in goals]
    blocks, robots, held = state_arrays(env, states)
    try:
        return prob.lower_bounds(blocks, robots, held, handles)
    except ValueError as exc:
        raise AntplanError(str(exc)) from None


def plan_ends(
    env: Env, state: State, targets: Sequence[State], max_nodes: int
) -> list[tuple[int, State]]:
    """(cost, end state) of an optimal plan from ``state`` to each exact placement
    ``env.state_goal(target)`` (hand-empty targets), in one native call: the plan the
    planner's ``solve`` finds, not expanded (cost -1: unsolvable)."""
    prob = compile_env(env)
    if not isinstance(state, State):
        raise AntplanError(f"state: expected a State, got {type(state).__name__}")
    rows, _, _ = state_arrays(env, targets)
    try:
        costs, ends = prob.solve_to_many(state.blocks, state.robot, state.held, rows, max_nodes)
    except (ValueError, TypeError) as exc:
        raise AntplanError(f"state: {exc}") from None
    if (costs == -2).any():
        raise AntplanError(f"native planner: search node limit ({max_nodes}) exceeded")
    n = len(env.blocks)
    return [
        (c, State(tuple(e[:n]), e[n], e[n + 1]))
        for c, e in zip(costs.tolist(), ends.tolist(), strict=True)
    ]


_TARGETS_KEY = "native.task_targets"
_DECIDE_KEY = "native.decide"
_GRAPH_KEY = "native.graph_layout"


def task_targets(env: Env, task) -> np.ndarray:
    """Per block the region ``task`` puts it in, or -1 (Alg. 1's restriction of the candidate
    locations, as :func:`antplan.domains.blockworld.goals.alternate_goal_states`; cached)."""
    cache = env.memo.setdefault(_TARGETS_KEY, {})
    out = cache.get(task)
    if out is None:
        out = np.full(len(env.blocks), -1, dtype=np.int32)
        for b, r in task.directives:
            out[env.block(b)] = env.region(r)
        cache[task] = out
    return out


_ORACLE_KEY = "native.oracle"


def exact_climb(env: Env, state: State, drawn: np.ndarray, max_nodes: int) -> Climb:
    """:meth:`NativePlanner.exact_climb` (the env's oracle, with its memo, is kept in
    ``env.memo``)."""

    oracle = _oracle(env, max_nodes)
    if not isinstance(state, State):
        raise AntplanError(f"state: expected a State, got {type(state).__name__}")
    try:
        initial, trace, moves, blocks, robot, held = oracle.climb(
            state.blocks, state.robot, state.held, [int(t) for t in drawn]
        )
    except LookupError as exc:  # "task J is unsolvable"
        task = env.tasks[int(str(exc).split()[1])][0]
        raise AntplanError(
            f"environment {env.seed}: task '{task}' unsolvable while preparing"
        ) from None
    except (ValueError, TypeError) as exc:
        env.check_state(state)
        raise AntplanError(f"state: {exc}") from None
    except RuntimeError as exc:
        raise AntplanError(f"native planner: {exc} ({max_nodes})") from None
    steps = []
    here = state
    for _, task, cost, n_actions, macros in moves:
        actions = expand_macros(env, here, macros)
        if len(actions) != n_actions:  # the native count is the Python expansion's
            raise AntplanError("native planner: a preparation move's action count disagrees")
        here = env.plan_end(here, actions)
        steps.append(ClimbMove(task, actions, cost))
    end = State(blocks, robot, held)
    if here != end:
        raise AntplanError("native planner: the preparation's moves do not reach its state")
    return Climb(end, float(initial), np.asarray(trace, dtype=np.float64), tuple(steps))


def _oracle(env: Env, max_nodes: int):
    """The env's native oracle (its tasks' exact V_AP with the memo), kept in ``env.memo``."""
    from antplan.anticipation.cost import task_goals, task_probabilities

    oracle = env.memo.get(_ORACLE_KEY)
    if oracle is None or oracle[0] != max_nodes:
        handles = [compile_goal(env, g) for g in task_goals(env)]
        probs = task_probabilities(env).tolist()
        oracle = (max_nodes, compile_env(env).oracle(handles, probs, max_nodes))
        env.memo[_ORACLE_KEY] = oracle
    return oracle[1]


@dataclass(frozen=True)
class OracleDecision:
    """:meth:`NativePlanner.exact_decide`'s result: the executed plan (``cost``, ``actions``,
    ``end``), |G_tau| (``total``), the chosen candidate and the exact V_AP of it and of the
    myopic end state."""

    cost: int
    actions: tuple
    end: State
    total: int
    chosen: int
    estimate: float
    myopic_estimate: float


def exact_decide(
    env: Env, state: State, task, goal: Goal, limit: int, weight: float, max_nodes: int
) -> OracleDecision | None:
    """:meth:`NativePlanner.exact_decide` (None when G_tau reaches ``limit``: sampled, not
    decided natively)."""
    if not isinstance(state, State):
        raise AntplanError(f"state: expected a State, got {type(state).__name__}")
    oracle = _oracle(env, max_nodes)
    try:
        myopic, total, capped, chosen, est, est0, cost, macros, blocks, robot = oracle.decide(
            state.blocks, state.robot, state.held, compile_goal(env, goal),
            task_targets(env, task), limit, float(weight),
        )  # fmt: skip
    except LookupError as exc:  # "task J is unsolvable" from some end state
        task_j = env.tasks[int(str(exc).split()[1])][0]
        raise AntplanError(f"environment {env.seed}: task '{task_j}' is unsolvable") from None
    except (ValueError, TypeError) as exc:
        env.check_state(state)
        raise AntplanError(f"state: {exc}") from None
    except RuntimeError as exc:
        raise AntplanError(f"environment {env.seed}: native planner: {exc}") from None
    if myopic[0] < 0:
        raise AntplanError(f"environment {env.seed}: task '{task}' is unsolvable")
    if capped:
        return None
    actions = expand_macros(env, state, macros)
    return OracleDecision(
        int(cost), actions, State(blocks, robot, -1 if chosen else myopic[4]), int(total),
        int(chosen), float(est), float(est0),
    )  # fmt: skip


@dataclass(frozen=True)
class ClimbMove:
    """One move of :meth:`NativePlanner.exact_climb`: task ``task``'s plan prefix and its cost."""

    task: int
    actions: tuple
    cost: int


@dataclass(frozen=True)
class Climb:
    """:meth:`NativePlanner.exact_climb`'s result: the prepared state, the initial value, the
    value after every round and the moves."""

    state: State
    initial: float
    trace: np.ndarray
    moves: tuple[ClimbMove, ...]


class NativePlan:
    """A native optimal plan from ``start``: ``cost``, the ``end`` state it reaches and its PDDL
    ``actions``, expanded from the macro steps only when first asked for."""

    __slots__ = ("env", "start", "cost", "macros", "end", "_actions")

    def __init__(self, env: Env, start: State, result: tuple, max_nodes: int):
        cost, macros, blocks, robot, held = result
        if cost == -2:
            raise AntplanError(f"native planner: search node limit ({max_nodes}) exceeded")
        self.env, self.start, self.cost, self.macros = env, start, int(cost), macros
        self.end = State(blocks, robot, held)
        self._actions: tuple | None = None

    @property
    def solved(self) -> bool:
        return self.cost >= 0

    @property
    def actions(self) -> tuple:
        if self._actions is None:
            self._actions = expand_macros(self.env, self.start, self.macros)
        return self._actions


class NativeDecision(NativePlan):
    """One task's myopic plan and Alg. 1's G_tau from where it ends, in one native call (the
    Gymnasium env's decision step): ``total`` candidates, the first ``keep`` of them as
    ``rows`` (``(k, n_blocks + 1)`` int32: block locations, then the robot place) and as
    :attr:`candidates`. Equal to ``env.alternate_goal_states`` of the plan (the capped case is
    that very function); tests/gym/test_fast_path.py compares them step by step."""

    __slots__ = ("total", "rows", "_cands", "_max_nodes", "_prob")

    def __init__(self, env, state, task, goal, limit: int, keep: int, max_nodes: int):
        tasks = env.memo.setdefault(_DECIDE_KEY, {})
        compiled = tasks.get(task)
        if compiled is None or (compiled[3] is not goal and compiled[3] != goal):
            compiled = compile_env(env), compile_goal(env, goal), task_targets(env, task), goal
            tasks[task] = compiled
        prob, handle, targets, _ = compiled
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a State, got {type(state).__name__}")
        try:
            plan, total, capped, rows = prob.decide(
                state.blocks, state.robot, state.held, handle, targets, limit, keep, max_nodes
            )
        except (ValueError, TypeError) as exc:
            env.check_state(state)  # the friendlier message, with block names
            raise AntplanError(f"state: {exc}") from None
        super().__init__(env, state, plan, max_nodes)
        self._max_nodes, self._cands, self._prob = max_nodes, None, prob
        if capped:  # G_tau is sampled (goals.py): the reference function itself
            cands = env.alternate_goal_states(state, task, self.actions, self.end, limit)
            total, self._cands = len(cands), cands[:keep]
            enc = env.encode_states(self._cands)
            rows = np.column_stack([enc["blocks"], enc["robot"]]).astype(np.int32)
        self.total, self.rows = int(total), rows

    @property
    def candidates(self) -> list[State]:
        """The first ``keep`` candidate states (the plan's end state first)."""
        if self._cands is None:
            nb = len(self.env.blocks)
            rest = [State(tuple(r[:nb]), r[nb]) for r in self.rows[1:].tolist()]
            self._cands = [self.end, *rest]
        return self._cands

    def columns(self) -> dict[str, np.ndarray]:
        """``env.encode_states(self.candidates)`` straight from the rows."""
        nb = len(self.env.blocks)
        return {"blocks": self.rows[:, :nb], "robot": self.rows[:, nb]}

    def graph(self, state: State) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``state``'s GNN graph (a state of this env) without a robot node, ``(x, kinds,
        links)`` as :func:`antplan.domains.blockworld.graph.single_state_graph` builds it
        (kinds 0 for its static links, then 1), in one native call; None if a block is held."""
        if state.held >= 0 or not self.env.blocks:
            return None
        lay = self.env.memo.get(_GRAPH_KEY)
        if lay is None:
            from antplan.domains.blockworld.graph import _XY, _layout

            g = _layout(self.env, False)
            links = np.ascontiguousarray(g.static_edges.T, dtype=np.int64)
            xy = np.ascontiguousarray(g.place_xy, dtype=np.float32)
            x = np.ascontiguousarray(g.x_static, dtype=np.float32)
            lay = (x, xy, links, g.first_location, g.first_block, _XY.start)
            self.env.memo[_GRAPH_KEY] = lay
        return _native.state_graph(*lay, state.blocks)

    def plan_to(self, i: int) -> NativePlan:
        """An optimal plan from the start state to candidate ``i`` exactly (the plan A.P.
        executes: the goal ``env.state_goal(candidate)``), and where it ends."""
        s = self.start
        target = self.rows[i, : len(s.blocks)]  # a row of a C-contiguous array: contiguous
        result = self._prob.solve_to(s.blocks, s.robot, s.held, target, self._max_nodes)
        return NativePlan(self.env, s, result, self._max_nodes)


class NativePlanner:
    """The C++ exact planner behind the :class:`~antplan.core.types.Planner` protocol."""

    name = "native"
    capabilities = (
        Capability.SOLVE
        | Capability.SOLVE_MANY
        | Capability.COST_MATRIX
        | Capability.WAYPOINTS
        | Capability.DECIDE
        | Capability.EXACT_DECIDE
        | Capability.EXACT_CLIMB
    )

    def __init__(self, max_nodes: int | None = None):
        mod = native_module()
        self.max_nodes = int(mod.DEFAULT_MAX_NODES if max_nodes is None else max_nodes)
        if self.max_nodes < 1:
            raise AntplanError(f"native option 'max_nodes': expected >= 1, got {max_nodes!r}")

    def __repr__(self) -> str:
        return "NativePlanner()"

    def _run(self, env: Env, state: State, goal: Goal, want_plan: bool):
        prob = compile_env(env)
        handle = compile_goal(env, goal)
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a State, got {type(state).__name__}")
        try:
            return prob.solve(
                state.blocks, state.robot, state.held, handle, want_plan, self.max_nodes
            )
        except (ValueError, TypeError) as exc:
            env.check_state(state)  # the friendlier message, with block names
            raise AntplanError(f"state: {exc}") from None

    def solve(self, env: Env, state: State, goal: Goal) -> PlanResult:
        """Optimal plan from ``state`` to ``goal`` (SOLVED or UNSOLVABLE)."""
        t0 = time.perf_counter()
        cost, macros, expanded, generated = self._run(env, state, goal, True)
        stats = {"expanded": expanded, "generated": generated}
        if cost == -2:
            stats["message"] = f"search node limit ({self.max_nodes}) exceeded"
            return PlanResult(Status.OUT_OF_MEMORY, stats=stats)
        if cost < 0:
            return PlanResult(Status.UNSOLVABLE, stats=stats)
        actions = expand_macros(env, state, macros)
        stats["macros"] = len(macros)
        stats["seconds"] = time.perf_counter() - t0
        return PlanResult(Status.SOLVED, int(cost), actions, stats)

    def cost(self, env: Env, state: State, goal: Goal) -> int:
        """Optimal cost only (-1 if unsolvable): the fastest single call."""
        cost = self._run(env, state, goal, False)[0]
        if cost == -2:
            raise AntplanError(f"native planner: search node limit ({self.max_nodes}) exceeded")
        return int(cost)

    def solve_many(self, env: Env, state: State, goals: Sequence[Goal]) -> np.ndarray:
        """Optimal costs of ``goals`` from ``state``, int64 (-1 where unsolvable)."""
        return solve_many_tasks(env, state, goals)

    def lower_bounds(self, env: Env, states: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
        """Admissible lower bounds of the optimal costs (:func:`lower_bounds`)."""
        return lower_bounds(env, states, goals)

    def plan_ends(
        self, env: Env, state: State, targets: Sequence[State]
    ) -> list[tuple[int, State]]:
        """(cost, end state) of the plans ``solve`` finds to exact placements."""
        return plan_ends(env, state, targets, self.max_nodes)

    def target_bounds(self, env: Env, state: State, targets: Sequence[State]) -> np.ndarray:
        """Admissible lower bounds ``(len(targets),)`` int64 of the optimal cost from ``state``
        to each target's placement (what :meth:`plan_ends` plans): the search heuristic, no
        search."""
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a State, got {type(state).__name__}")
        rows, _, _ = state_arrays(env, targets)
        try:
            return compile_env(env).bounds_to_many(state.blocks, state.robot, state.held, rows)
        except (ValueError, TypeError) as exc:
            raise AntplanError(f"state: {exc}") from None

    def end_bounds(self, env: Env, targets: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
        """Admissible lower bounds ``(len(targets), len(goals))`` int64 of each goal's optimal
        cost from any end a plan to the target's placement (:meth:`plan_ends`) can reach: the
        placement is pinned, the robot may end at any place, so the least :meth:`lower_bounds`
        over the robot at every place. A target that holds a block gets 0."""
        targets = list(targets)
        out = np.zeros((len(targets), len(goals)), dtype=np.int64)
        rows = [i for i, t in enumerate(targets) if isinstance(t, State) and t.held == -1]
        if not rows:
            return out
        blocks = state_arrays(env, [targets[i] for i in rows])[0]
        places = env.n_locations + 1
        placed = np.repeat(blocks, places, axis=0)
        robots = np.tile(np.arange(places, dtype=np.int32), len(targets))
        prob, handles = compile_env(env), [compile_goal(env, g) for g in goals]
        held = np.full(len(placed), -1, dtype=np.int32)
        try:
            bounds = prob.lower_bounds(placed, robots, held, handles)
        except ValueError as exc:
            raise AntplanError(str(exc)) from None
        out[rows] = bounds.reshape(len(rows), places, -1).min(axis=1)
        return out

    def decide(self, env: Env, state: State, task, goal: Goal, limit: int, keep: int):
        """The myopic plan of ``task`` (goal ``goal``) and its first ``keep`` Alg. 1 candidates
        (at most ``limit``) in one native call: a :class:`NativeDecision`."""
        return NativeDecision(env, state, task, goal, limit, keep, self.max_nodes)

    def plan_waypoints(
        self, env: Env, state: State, goals: Sequence[Goal]
    ) -> list[list[Waypoint] | None]:
        """The waypoints of the plan :meth:`solve` finds for every goal (None: unsolvable), in
        one native call; equal to ``env.waypoints(state, solve(...).actions)``."""
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a State, got {type(state).__name__}")
        prob, handles = compile_env(env), [compile_goal(env, g) for g in goals]
        try:
            counts, rows, costs, acts = prob.waypoints_many(
                state.blocks, state.robot, state.held, handles, self.max_nodes
            )
        except (ValueError, TypeError) as exc:
            env.check_state(state)
            raise AntplanError(f"state: {exc}") from None
        except RuntimeError as exc:
            raise AntplanError(f"native planner: {exc} ({self.max_nodes})") from None
        n, k, out = len(state.blocks), 0, []
        rows, costs, acts = rows.tolist(), costs.tolist(), acts.tolist()
        for c in counts.tolist():
            if c < 0:
                out.append(None)
                continue
            out.append(
                [Waypoint(State(tuple(r[:n]), r[n]), w, a) for r, w, a in
                 zip(rows[k : k + c], costs[k : k + c], acts[k : k + c], strict=True)]
            )  # fmt: skip
            k += c
        return out

    def exact_decide(
        self, env: Env, state: State, task, goal: Goal, limit: int, weight: float
    ) -> OracleDecision | None:
        """The oracle's decision for ``task`` (Alg. 1's candidates, cost + ``weight`` x the
        exact V_AP of each candidate plan's end state, ties to the myopic end) in one native
        call: the choice of :class:`antplan.anticipation.planners.Anticipatory` with the exact
        estimator, bit for bit (tests/anticipation/test_ap_pruning_blockworld.py); None where
        G_tau reaches ``limit`` (then sampled in Python)."""
        return exact_decide(env, state, task, goal, limit, weight, self.max_nodes)

    def exact_climb(self, env: Env, state: State, drawn: np.ndarray) -> Climb:
        """Hill-climbing on the exact V_AP of ``env``'s tasks from ``state`` over the rounds'
        task indices ``drawn``, in one native call: :func:`antplan.anticipation.prepare.
        _climb_exact`'s result, bit for bit (tests/anticipation/test_prepare_exact.py)."""
        return exact_climb(env, state, drawn, self.max_nodes)

    cost_matrix = staticmethod(cost_matrix)
    solve_many_states = staticmethod(solve_many_states)
