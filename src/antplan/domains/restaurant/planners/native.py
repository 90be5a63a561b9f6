"""The restaurant's native exact planner: C++ A* over macro steps (``antplan._restaurant``).

:class:`NativePlanner` (registry name ``native``) solves the restaurant PDDL task optimally
(the same costs as Fast Downward; native/restaurant.cpp gives the optimality argument). Batches
release the GIL and may share the work among ``threads`` C++ threads:

* ``solve_many(env, state, goals) -> (G,) int64``: one state's task costs (V_AP's inner loop),
* ``cost_matrix(env, states, goals) -> (N, G) int64``,

-1 where a goal is unsolvable. Each search is bounded by memory (``memory_limit_mb``, default
2048) and optionally by time (``time_limit`` seconds), never by a node count; a search that
reaches a limit is an :class:`AntplanError` naming the limit (``solve``: OUT_OF_MEMORY or
TIMEOUT with that message). For the oracle (:mod:`antplan.anticipation.planners`):
``lower_bounds(env, states, goals) -> (N, G) int64``, the search heuristic (admissible, no
search) that its branch and bound on the exact V_AP reads, and ``plan_ends(env, state,
targets)``, the (cost, end state) of the optimal plan to each target state as an exact goal.
The compiled environment and goals are cached in ``env.memo``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Goal, PlanResult, Status
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.world import Env

REBUILD_HINT = (
    "rebuild it: pip install --force-reinstall --no-deps . (developers: pip install -e .)"
)
ABI_VERSION = 3

try:
    from antplan import _restaurant
except ImportError as _exc:  # pragma: no cover - exercised only without a build
    _restaurant = None
    _IMPORT_ERROR = str(_exc)
else:
    _IMPORT_ERROR = ""
    if _restaurant.abi_version() != ABI_VERSION:  # pragma: no cover - a stale build
        _IMPORT_ERROR = f"antplan._restaurant has ABI {_restaurant.abi_version()}"
        _restaurant = None

_PROBLEM_KEY = "native.problem"
_GOALS_KEY = "native.goals"
_EXACT_KEY = "native.exact_goals"
_TUPLE_KEY = "native.goal_tuples"
_ROWS_KEY = "native.rows"
_TUPLES_KEPT = 16
_MAX_CACHED_GOALS = 20_000

# Step codes of the C++ planner (enum Op in native/restaurant.hpp) -> action tuples.
_NAMED = {
    3: "fill",
    5: "pour",
    6: "drain",
    7: "make-coffee",
    8: "wash",
}
_SPREAD: Action = ("apply-spread", "bread", "orangespread", "knife1")
_FRUIT: Action = ("make-fruit-bowl", "apple", "bowl1", "knife1")


def native_module():
    """The extension module, or :class:`AntplanError` saying how to rebuild it."""
    if _restaurant is None:
        raise AntplanError(
            "the restaurant planner extension antplan._restaurant is not available "
            f"({_IMPORT_ERROR}); " + REBUILD_HINT
        )
    return _restaurant


def compile_env(env: Env):
    """The environment's move costs compiled for the C++ planner (validated; cached)."""
    prob = env.memo.get(_PROBLEM_KEY)
    if prob is None:
        mod = native_module()
        cost = np.asarray(env.move_cost)
        if cost.shape != (m.N_PLACES, m.N_PLACES) or not np.issubdtype(cost.dtype, np.integer):
            raise AntplanError(
                f"move_cost: expected a {m.N_PLACES} x {m.N_PLACES} integer matrix, got "
                f"shape {cost.shape} dtype {cost.dtype}"
            )
        try:
            prob = mod.Problem(np.ascontiguousarray(cost, dtype=np.int64))
        except (ValueError, TypeError) as exc:
            raise AntplanError(f"environment {env.seed}: move_cost: {exc}") from None
        env.memo[_PROBLEM_KEY] = prob
    return prob


def compile_goal(env: Env, goal: Goal):
    """The goal compiled for the C++ planner (checked by ``env.goal_spec``; cached)."""
    if not isinstance(goal, Goal):
        raise AntplanError(f"goal: expected a Goal, got {type(goal).__name__}")
    goals = env.memo.setdefault(_GOALS_KEY, {})
    handle = goals.get(goal)
    if handle is None:
        prob = compile_env(env)
        spec = env.goal_spec(goal)
        at = np.full(m.N_OBJECTS, -1, dtype=np.int32)
        for o, c in spec.at:
            at[o] = c
        machine = -1 if spec.machine is None else int(spec.machine)
        try:
            handle = prob.goal(
                at, spec.hand_free, spec.water, spec.coffee, spec.empty, spec.clean,
                spec.dirty, spec.clear, spec.sandwich, spec.fruit, machine,
            )  # fmt: skip
        except ValueError as exc:
            raise AntplanError(f"goal {goal}: {exc}") from None
        _remember(goals, goal, handle)
    return handle


def compile_goals(env: Env, goals: Sequence[Goal]) -> list:
    """:func:`compile_goal` of each goal; a tuple's handles are kept by its identity (the
    exact V_AP passes a few tuples per environment, ``task_goals`` and ``task_chunks``,
    thousands of times), the last :data:`_TUPLES_KEPT` of them."""
    if not isinstance(goals, tuple):
        return [compile_goal(env, g) for g in goals]
    held = env.memo.setdefault(_TUPLE_KEY, {})
    entry = held.get(id(goals))
    if entry is None or entry[0] is not goals:
        if len(held) >= _TUPLES_KEPT:
            held.clear()
        entry = held[id(goals)] = (goals, [compile_goal(env, g) for g in goals])
    return entry[1]


def _remember(cache: dict, key, handle) -> None:
    """Cache a compiled goal, starting over once :data:`_MAX_CACHED_GOALS` are held."""
    if len(cache) >= _MAX_CACHED_GOALS:
        cache.clear()
    cache[key] = handle


def state_row(state: State) -> list[int]:
    """The 20 integers of a state as the C++ side reads them (``ROW_WIDTH``)."""
    return [
        *state.where,
        state.robot,
        state.held,
        state.dirty,
        state.water,
        state.coffee,
        int(state.machine_water),
        int(state.sandwich),
        int(state.fruit),
    ]


def state_rows(env: Env, states: Sequence[State]) -> np.ndarray:
    """``(N, 20)`` int32 rows of checked states (one state's row kept per state: the exact
    V_AP asks for the same one several times, its bounds, then its tasks in chunks)."""
    if len(states) == 1 and type(states[0]) is State:
        cache = env.memo.setdefault(_ROWS_KEY, {})
        row = cache.get(states[0])
        if row is None:
            if len(cache) >= _MAX_CACHED_GOALS:
                cache.clear()
            row = cache[states[0]] = _state_rows(env, states)
            row.setflags(write=False)
        return row
    return _state_rows(env, states)


def _state_rows(env: Env, states: Sequence[State]) -> np.ndarray:
    rows = []
    for s in states:
        if not isinstance(s, State):
            raise AntplanError(f"states: expected restaurant States, got {type(s).__name__}")
        rows.append(state_row(s))
    try:
        out = np.array(rows, dtype=np.int64).reshape(len(rows), 20)
    except (OverflowError, TypeError, ValueError) as exc:
        raise AntplanError(f"states: expected integer fields ({exc})") from None
    if out.size and (out.min() < -1 or out.max() >= 1 << m.N_OBJECTS):
        for s in states:
            env.check_state(s)
    return np.ascontiguousarray(out, dtype=np.int32)


def state_goal_args(target: State) -> tuple:
    """The C++ ``Problem.goal`` arguments of ``env.state_goal(target)`` (as
    :func:`compile_goal` passes them), straight from the state's fields."""
    water = target.water & m.FILLABLE
    coffee = target.coffee & m.FILLABLE & ~water
    dirty = target.dirty & m.WASHABLE
    return (
        np.array(target.where, dtype=np.int32), target.held == -1, water, coffee,
        m.FILLABLE & ~(water | coffee), m.WASHABLE & ~dirty, dirty, 0, bool(target.sandwich),
        bool(target.fruit), int(bool(target.machine_water)),
    )  # fmt: skip


def compile_state_goal(env: Env, target: State):
    """``compile_goal(env, env.state_goal(target))`` without building the goal's atoms
    (:func:`state_goal_args`); ``target`` is checked once, the handle cached by state."""
    goals = env.memo.setdefault(_EXACT_KEY, {})
    handle = goals.get(target)
    if handle is None:
        env.check_state(target)
        try:
            handle = compile_env(env).goal(*state_goal_args(target))
        except ValueError as exc:
            raise AntplanError(f"target {target}: {exc}") from None
        _remember(goals, target, handle)
    return handle


def replay_steps(state: State, steps: Sequence[tuple[int, int, int, int]]) -> State:
    """Where the C++ steps ``(op, a, b, c)`` lead from ``state``, preconditions unchecked: the
    ``Env.plan_end`` of their :func:`step_action` tuples, without the name look-ups."""
    where, robot, held = list(state.where), state.robot, state.held
    dirty, water, coffee = state.dirty, state.water, state.coffee
    tank, sandwich, fruit = state.machine_water, state.sandwich, state.fruit
    for op, a, b, _ in steps:
        bit = 1 << a
        if op == 0:
            robot = b
        elif op == 1:
            where[a], held = -1, a
        elif op == 2:
            where[a], held = b, -1
        elif op in (3, 4):
            water |= bit
        elif op in (5, 6):
            water, tank = water & ~bit, tank or op == 5
        elif op == 7:
            coffee, dirty, tank = coffee | bit, dirty | bit, False
        elif op == 8:
            dirty &= ~bit
        elif op == 9:
            sandwich, dirty = True, dirty | 1 << m.KNIFE
        elif op == 10:
            fruit, dirty = True, dirty | 1 << m.KNIFE | 1 << m.BOWL
        else:
            raise AntplanError(f"native planner: unknown step code {op}")
    return State(tuple(where), robot, held, dirty, water, coffee, tank, sandwich, fruit)


def _integer(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def step_action(op: int, a: int, b: int, c: int) -> Action:
    """One C++ step ``(op, a, b, c)`` as the action tuple ``Env.apply`` takes."""
    if op == 0:
        return ("move", m.PLACES[a], m.PLACES[b])
    if op in (1, 2):
        return ("pick" if op == 1 else "place", m.OBJECTS[a], m.CONTAINERS[b])
    if op == 4:
        return ("refill", m.OBJECTS[a], m.OBJECTS[b], m.CONTAINERS[c])
    if op == 9:
        return _SPREAD
    if op == 10:
        return _FRUIT
    return (_NAMED[op], m.OBJECTS[a])


class NativePlanner:
    """The C++ exact planner behind the :class:`~antplan.core.types.Planner` protocol.

    ``threads``: C++ threads of the batch calls; ``memory_limit_mb``: the memory one search
    may use (its nodes, open list and hash table; default 2048); ``time_limit``: seconds one
    search may take (default None: no limit). A search that reaches either gives up
    (``solve``: OUT_OF_MEMORY or TIMEOUT; the other calls raise :class:`AntplanError`), and
    the message names the limit.
    """

    name = "native"
    capabilities = Capability.SOLVE | Capability.SOLVE_MANY | Capability.COST_MATRIX

    def __init__(
        self, threads: int = 1, memory_limit_mb: int | None = None, time_limit: float | None = None
    ):
        mod = native_module()
        if not _integer(threads) or not 1 <= threads <= 1024:
            raise AntplanError(f"native option 'threads': expected 1-1024, got {threads!r}")
        mb = mod.DEFAULT_MEMORY_LIMIT_MB if memory_limit_mb is None else memory_limit_mb
        if not _integer(mb) or not 1 <= mb <= 1 << 30:
            raise AntplanError(
                f"native option 'memory_limit_mb': expected an integer 1 to 2^30, got {mb!r}"
            )
        if time_limit is not None and (
            not isinstance(time_limit, (int, float)) or isinstance(time_limit, bool)
            or not 0 < time_limit <= 1e9
        ):  # fmt: skip
            raise AntplanError(
                f"native option 'time_limit': expected seconds > 0 (or None), got {time_limit!r}"
            )
        self.threads, self.memory_limit_mb = int(threads), int(mb)
        self.time_limit = None if time_limit is None else float(time_limit)

    def __repr__(self) -> str:
        weight = "" if self.weight == 1.0 else f", weight={self.weight:g}"
        return (
            f"{type(self).__name__}(threads={self.threads}, memory_limit_mb="
            f"{self.memory_limit_mb}, time_limit={self.time_limit}{weight})"
        )

    weight = 1.0
    """f = g + weight x h: 1, the optimal A* (:class:`WeightedNativePlanner` sets more)."""

    @property
    def _limits(self) -> tuple[int, float, float]:
        """The C++ calls' (memory_limit_mb, time_limit, weight) arguments (0: no time limit)."""
        return self.memory_limit_mb, self.time_limit or 0.0, self.weight

    def limit_message(self, code: int) -> str:
        """What a search that stopped with ``code`` (-2 memory, -3 time) ran into."""
        if code == _restaurant.TIME_LIMIT:
            return f"native planner: time limit ({self.time_limit:g} s) reached"
        return f"native planner: memory limit ({self.memory_limit_mb} MB) reached"

    def _run(self, env: Env, state: State, goal: Goal, want_plan: bool) -> tuple:
        prob, handle = compile_env(env), compile_goal(env, goal)
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a restaurant State, got {type(state).__name__}")
        try:
            return prob.solve(state_row(state), handle, want_plan, *self._limits)
        except (ValueError, TypeError) as exc:
            env.check_state(state)  # the friendlier message, with object names
            raise AntplanError(f"state: {exc}") from None

    def solve(self, env: Env, state: State, goal: Goal) -> PlanResult:
        """Optimal plan from ``state`` to ``goal`` (SOLVED, UNSOLVABLE, or OUT_OF_MEMORY /
        TIMEOUT with the limit in ``stats["message"]``)."""
        t0 = time.perf_counter()
        cost, steps, expanded, generated, peak = self._run(env, state, goal, True)
        stats = {"expanded": expanded, "generated": generated, "peak_bytes": peak}
        if cost < -1:
            stats["message"] = self.limit_message(cost)
            timeout = cost == _restaurant.TIME_LIMIT
            return PlanResult(Status.TIMEOUT if timeout else Status.OUT_OF_MEMORY, stats=stats)
        if cost < 0:
            return PlanResult(Status.UNSOLVABLE, stats=stats)
        actions = tuple(step_action(*st) for st in steps)
        stats["seconds"] = time.perf_counter() - t0
        return PlanResult(Status.SOLVED, int(cost), actions, stats)

    def cost(self, env: Env, state: State, goal: Goal) -> int:
        """Optimal cost only (-1 if unsolvable)."""
        cost = self._run(env, state, goal, False)[0]
        if cost < -1:
            raise AntplanError(f"{self.limit_message(cost)} (task {goal})")
        return int(cost)

    def heuristic(self, env: Env, state: State, goal: Goal) -> int:
        """The search's admissible estimate of ``state`` (-1 marks a detected dead end)."""
        env.check_state(state)
        return int(compile_env(env).heuristic(state_row(state), compile_goal(env, goal)))

    def cost_matrix(self, env: Env, states: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
        """Optimal costs ``(len(states), len(goals))`` int64, -1 where unsolvable."""
        prob = compile_env(env)
        handles = compile_goals(env, goals)
        rows = state_rows(env, list(states))
        try:
            out = prob.costs(rows, handles, self.threads, *self._limits)
        except ValueError as exc:
            raise AntplanError(str(exc)) from None
        if (out < -1).any():
            i, j = (int(k[0]) for k in np.nonzero(out < -1))
            raise AntplanError(f"{self.limit_message(int(out[i, j]))} (goal {goals[j]})")
        return out

    def solve_many(self, env: Env, state: State, goals: Sequence[Goal]) -> np.ndarray:
        """Optimal costs ``(len(goals),)`` of ``goals`` from ``state``."""
        return self.cost_matrix(env, [state], goals)[0]

    def lower_bounds(self, env: Env, states: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
        """Admissible lower bounds of :meth:`cost_matrix`: ``(len(states), len(goals))`` int64.

        The search's heuristic at each start state (no search; about 2 us per pair, all in
        one C++ call). Where it detects a dead end (-1: the goal is
        unsolvable, its cost infinite; ``cost_matrix`` says -1) the bound is 0: finite, below
        every cost, and the bound least likely to prune the state, so an exact V_AP of it
        still reports the unsolvable task as the unpruned oracle would.
        """
        return self._heuristics(env, list(states), goals, False)

    @staticmethod
    def _heuristics(env: Env, states: list, goals: Sequence[Goal], every_place: bool):
        """The C++ heuristics of every (state, goal), a dead end (-1) as 0; ``every_place``:
        the least over the robot at every place."""
        prob = compile_env(env)
        handles = compile_goals(env, goals)
        rows = state_rows(env, states)
        try:
            out = prob.heuristics(rows, handles, every_place)
        except ValueError as exc:  # C++'s check of a row: the friendlier message, with names
            for s in states:
                env.check_state(s)
            raise AntplanError(f"states: {exc}") from None
        np.maximum(out, 0, out=out)  # -1 (a detected dead end) -> 0, still a lower bound
        return out

    def target_bounds(self, env: Env, state: State, targets: Sequence[State]) -> np.ndarray:
        """Admissible lower bounds ``(len(targets),)`` int64 of the optimal cost from
        ``state`` to each target as an exact goal (what :meth:`plan_ends` plans); a detected
        dead end gives 0, as in :meth:`lower_bounds`."""
        env.check_state(state)
        for target in targets:
            if not isinstance(target, State):
                raise AntplanError(
                    f"targets: expected restaurant States, got {type(target).__name__}"
                )
        handles = [compile_state_goal(env, t) for t in targets]
        out = compile_env(env).heuristics(state_rows(env, [state]), handles)[0]
        np.maximum(out, 0, out=out)
        return out

    def end_bounds(self, env: Env, targets: Sequence[State], goals: Sequence[Goal]) -> np.ndarray:
        """Admissible lower bounds ``(len(targets), len(goals))`` int64 of each goal's optimal
        cost from ``env.settle(end)``, for every ``end`` a plan to the target as an exact goal
        (:meth:`plan_ends`) can reach: the goal pins everything but the robot's place, so the
        bound is the least :meth:`lower_bounds` over the robot at every place. A target that
        is not hand-free (the goal leaves the held object open) gets 0."""
        targets = list(targets)
        rows = [i for i, t in enumerate(targets) if isinstance(t, State) and t.held == -1]
        out = np.zeros((len(targets), len(goals)), dtype=np.int64)
        if not rows:
            return out
        settled = [env.settle(targets[i]) for i in rows]
        out[rows] = self._heuristics(env, settled, goals, True)
        return out

    def plan_ends(
        self, env: Env, state: State, targets: Sequence[State]
    ) -> list[tuple[int, State]]:
        """(cost, end state) of the optimal plan from ``state`` to each target as an exact goal
        (``env.state_goal(target)``): the plan :meth:`solve` finds, its end (the robot's place
        included) replayed from the C++ steps; cost -1 (end ``state``) where unsolvable. A
        search that reaches a limit raises :class:`AntplanError` naming it.

        The same search as solving each, minus the Python goal building, action tuples and
        replay by name (about half the time per target)."""
        prob = compile_env(env)
        env.check_state(state)
        row = state_row(state)
        out = []
        for target in targets:
            if not isinstance(target, State):
                raise AntplanError(
                    f"targets: expected restaurant States, got {type(target).__name__}"
                )
            handle = compile_state_goal(env, target)
            try:
                cost, steps, _, _, _ = prob.solve(row, handle, True, *self._limits)
            except (ValueError, TypeError) as exc:  # checked above: not expected
                raise AntplanError(f"state: {exc}") from None
            if cost < -1:
                raise AntplanError(f"{self.limit_message(cost)} (an exact goal)")
            out.append((int(cost), replay_steps(state, steps) if cost >= 0 else state))
        return out


class WeightedNativePlanner(NativePlanner):
    """The same search as a weighted A* (f = g + ``weight`` x h): satisficing, each plan costs
    at most ``weight`` x the optimum (h is admissible; nodes are reopened). The follow-up's
    myopic planner is satisficing (Fast Downward's ff-astar with weighted and greedy
    fallbacks); this backend (registry name ``weighted``) measures what that changes
    (docs/results-restaurant.md, "Protocol differences"). The bound methods stay admissible:
    they bound the optimum, hence every plan."""

    name = "weighted"

    def __init__(
        self,
        weight: float = 2.0,
        threads: int = 1,
        memory_limit_mb: int | None = None,
        time_limit: float | None = None,
    ):
        super().__init__(threads, memory_limit_mb, time_limit)
        if (
            isinstance(weight, bool)
            or not isinstance(weight, (int, float))
            or not (1.0 <= weight <= 100.0)
        ):
            raise AntplanError(f"native option 'weight': expected 1 to 100, got {weight!r}")
        self.weight = float(weight)
