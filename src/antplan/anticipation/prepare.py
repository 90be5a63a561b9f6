"""Preparation: task-free hill-climbing on the (estimated) anticipatory cost (paper VI, Eq. 4).

Starting from s, each of ``iterations`` rounds samples a task tau ~ P(tau), follows tau's optimal
plan from the current state and evaluates the estimate on the env's waypoints along the way
(:meth:`~antplan.core.domain.Env.waypoints`; in the blockworld, after every ``place``, hand
empty). If the best of them has a lower estimate than the current state, the robot moves there
(executing the plan's prefix, whose cost is the preparation cost) and that state becomes the
current one.

The rounds are evaluated in blocks without changing the result: tasks are drawn up front (the
draws do not depend on the state), and while the state does not change, all remaining distinct
tasks are planned and their states scored in one estimator batch; the first round that improves
moves the robot and the rest of the block is recomputed from the new state. This is exactly the
sequential algorithm with fewer, larger estimator calls.

``method="anneal"`` is the follow-up's simulated annealing instead (:func:`anneal`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from antplan.anticipation.cost import ExactVAP, draw_tasks, expected_cost, task_goals
from antplan.core.domain import Env, State, Waypoint
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Planner
from antplan.planning.base import has
from antplan.planning.simulate import simulate, validate

METHODS = ("hill-climb", "anneal")
"""The preparation methods of :func:`prepare` (the paper's, the follow-up's)."""
ANNEAL_ITERATIONS, ANNEAL_T0, ANNEAL_COOLING, ANNEAL_T_MIN = 5000, 1000.0, 0.99, 1.0
"""The follow-up's annealing schedule (``planners/anticipatory_planner.py``)."""
ANNEAL_LEG = 6
"""Most objects one optimal leg of the annealed preparation's plan relocates."""
_ANNEAL_TAG = 0xA77EA1


@dataclass(frozen=True)
class Preparation:
    """The prepared state, the actions and cost that reached it, and the estimate per round."""

    state: State
    actions: tuple[Action, ...]
    cost: int
    trace: np.ndarray
    """Estimate of the current state after each round (length ``iterations``), float64."""
    initial_estimate: float
    moves: int
    method: str = "hill-climb"
    walk_cost: int | None = None
    """Annealing only, on request: the cost of executing every accepted move in turn (each
    planned optimally from where the previous one ended); ``cost`` is the direct plan's."""


@dataclass
class _Block:
    """The plans of a block's distinct tasks from one state and each task's best waypoint."""

    plans: dict[int, tuple[Action, ...]]
    ways: dict[int, list[Waypoint]]
    best_of: dict[int, tuple[float, int]]
    """task -> (lowest estimate along its plan, index of that waypoint); no waypoints: absent."""

    def add(self, other: _Block) -> None:
        """Take ``other``'s tasks (planned from the same state) into this block."""
        self.plans.update(other.plans)
        self.ways.update(other.ways)
        self.best_of.update(other.best_of)


def _plan_block(
    env: Env, state: State, tasks: Sequence[int], estimator, planner: Planner
) -> _Block:
    """Plan every task of ``tasks`` from ``state``; score all their waypoints in one batch.

    A planner with ``plan_waypoints`` gives the waypoints without the plans, which are then
    planned on demand (:meth:`_Block.plan`: only the task of a move needs its actions)."""
    ways: dict[int, list[Waypoint]] = {}
    plans: dict[int, tuple[Action, ...]] = {}
    if has(planner, Capability.WAYPOINTS):
        goals = task_goals(env)
        found = planner.plan_waypoints(env, state, [goals[t] for t in tasks])
        for t, w in zip(tasks, found, strict=True):
            if w is None:
                _unsolvable(env, t)
            ways[t] = w
    for t in tasks if not ways else ():
        plans[t] = _plan(env, state, t, planner)
        ways[t] = env.waypoints(state, plans[t])
    flat = [w for t in tasks for w in ways[t]]
    est = np.asarray(estimator(env, [w.state for w in flat]), dtype=np.float64) if flat else []
    best_of: dict[int, tuple[float, int]] = {}
    k = 0
    for t in tasks:
        n = len(ways[t])
        if n:
            j = int(np.argmin(est[k : k + n]))
            best_of[t] = (float(est[k + j]), j)
        k += n
    return _Block(plans, ways, best_of)


def _unsolvable(env: Env, t: int):
    raise AntplanError(
        f"environment {env.seed}: task '{env.tasks[t][0]}' unsolvable while preparing"
    )


def _plan(env: Env, state: State, t: int, planner: Planner) -> tuple[Action, ...]:
    """Task ``t``'s optimal plan from ``state``, as ``planner.solve`` finds it."""
    result = planner.solve(env, state, task_goals(env)[t])
    if not result.solved:
        _unsolvable(env, t)
    return tuple(tuple(a) for a in result.actions)


def _prefix(env: Env, state: State, plan: tuple[Action, ...], way: Waypoint) -> tuple:
    """The actions of ``plan`` up to ``way``; raises unless they reach it at its cost (the
    waypoint may come from a batch that did not return the plan)."""
    prefix = plan[: way.n_actions]
    trace = simulate(env, state, prefix)
    if trace.end != way.state or trace.cost != way.cost:
        raise AntplanError(f"environment {env.seed}: a preparation waypoint is off its plan")
    return prefix


def prepare(
    env: Env,
    state: State,
    estimator,
    iterations: int = 200,
    rng: np.random.Generator | None = None,
    *,
    planner: Planner | None = None,
    method: str = "hill-climb",
) -> Preparation:
    """Hill-climb from ``state`` on ``estimator(env, states)`` for ``iterations`` rounds.

    ``planner`` defaults to the env's domain default backend; ``rng`` (default seed 0) gives
    the rounds' tasks (:func:`~antplan.anticipation.cost.draw_tasks`). ``method="anneal"``
    runs :func:`anneal` instead (``iterations`` steps; the follow-up's: 5000).
    """
    if method not in METHODS:
        raise AntplanError(f"preparation method '{method}': expected one of {', '.join(METHODS)}")
    if method == "anneal":
        return anneal(env, state, estimator, iterations, rng, planner=planner)
    if iterations < 0:
        raise AntplanError(f"preparation iterations: expected >= 0, got {iterations}")
    if planner is None:
        from antplan.planning import get_planner

        planner = get_planner(domain=env.domain)
    rng = rng if rng is not None else np.random.default_rng(0)
    drawn = draw_tasks(env, rng, iterations)
    if isinstance(estimator, ExactVAP):
        return _climb_exact(env, state, estimator, drawn, planner)
    return _climb(env, state, estimator, drawn, planner)


FIRST_BLOCK = 4
"""Distinct tasks planned and scored in the first estimator batch from a state; each further
batch from the same state doubles, up to all that remain."""


def _climb(env: Env, state: State, estimator, drawn: np.ndarray, planner: Planner) -> Preparation:
    """:func:`prepare`'s hill-climbing in blocks: the distinct tasks of the rounds ahead are
    planned and their waypoints scored in one estimator batch per block (blocks of
    :data:`FIRST_BLOCK` tasks, doubling while the state stays); the first round that improves
    moves the robot and the next block starts from the new state. Every round's task is
    scored from the state it meets, so this is the sequential algorithm with fewer, larger
    estimator calls (tests/anticipation/test_prepare.py)."""
    current = state
    current_est = initial = float(np.asarray(estimator(env, [state]), dtype=np.float64)[0])
    actions: list[Action] = []
    cost, moves = 0, 0
    trace = np.empty(len(drawn), dtype=np.float64)
    block, size = _Block({}, {}, {}), FIRST_BLOCK
    for i, t in enumerate(drawn.tolist()):
        if t not in block.ways:
            todo = [u for u in dict.fromkeys(drawn[i:].tolist()) if u not in block.ways]
            block.add(_plan_block(env, current, todo[:size], estimator, planner))
            size *= 2
        if t in block.best_of and block.best_of[t][0] < current_est:
            value, j = block.best_of[t]
            way = block.ways[t][j]
            plan = block.plans.get(t) or _plan(env, current, t, planner)
            actions += _prefix(env, current, plan, way)
            cost += way.cost
            current, current_est, moves = way.state, value, moves + 1
            block, size = _Block({}, {}, {}), FIRST_BLOCK
        trace[i] = current_est
    return Preparation(current, tuple(actions), cost, trace, initial, moves)


def _climb_exact(
    env: Env, state: State, estimator: ExactVAP, drawn: np.ndarray, planner: Planner
) -> Preparation:
    """:func:`prepare`'s hill-climbing on the exact V_AP, the same result with less work.

    The rounds are taken one at a time (no block is planned ahead: only the rounds up to the
    first improvement are needed, and a task met again before the state changes reuses its
    answer), and a waypoint's exact V_AP is computed only where an admissible bound of it (the
    V_AP of the estimator's planner's ``lower_bounds``) is below the current value: elsewhere it
    cannot be below the current value, so it can be neither the best of its plan nor a move.
    ``expected_cost`` sums a row the same way in any batch, so the values and the choice are
    bit for bit those of the batched algorithm (tests/anticipation/test_prepare_exact.py)."""
    from antplan.planning import get_planner

    if has(planner, Capability.EXACT_CLIMB) and estimator.planner in (None, planner):
        climb = planner.exact_climb(env, state, drawn)
        actions = tuple(a for move in climb.moves for a in move.actions)
        cost = sum(move.cost for move in climb.moves)
        return Preparation(climb.state, actions, cost, climb.trace, climb.initial, len(climb.moves))
    vplanner = estimator.planner or get_planner(domain=env.domain)
    bounds = getattr(vplanner, "lower_bounds", None)
    current = state
    current_est = initial = float(estimator(env, [state])[0])
    actions: list[Action] = []
    cost, moves, i = 0, 0, 0
    trace = np.empty(len(drawn), dtype=np.float64)
    seen: dict[int, tuple | None] = {}
    while i < len(drawn):
        t = int(drawn[i])
        if t not in seen:
            seen[t] = _improvement(env, current, t, current_est, estimator, planner, bounds)
        hit = seen[t]
        if hit is not None:
            value, way, plan = hit
            actions += plan[: way.n_actions]
            cost += way.cost
            current, current_est, moves = way.state, value, moves + 1
            seen = {}
        trace[i] = current_est
        i += 1
    return Preparation(current, tuple(actions), cost, trace, initial, moves)


def _improvement(
    env: Env, state: State, t: int, value: float, estimator: ExactVAP, planner: Planner, bounds
) -> tuple[float, Waypoint, tuple[Action, ...]] | None:
    """(exact V_AP, waypoint, plan) of the lowest waypoint along task ``t``'s optimal plan from
    ``state`` (the first of equals) if it is below ``value``, else None."""
    plan = _plan(env, state, t, planner)
    ways = env.waypoints(state, plan)
    if not ways:
        return None
    if bounds is None:
        need = list(range(len(ways)))
    else:
        lower = expected_cost(env, bounds(env, [w.state for w in ways], task_goals(env)))
        need = [k for k in range(len(ways)) if lower[k] < value]
    if not need:
        return None
    exact = estimator(env, [ways[k].state for k in need])
    j = int(np.argmin(exact))
    return (float(exact[j]), ways[need[j]], plan) if exact[j] < value else None


# -- simulated annealing (the follow-up's preparation) ----------------------------------------
def _schedule(iterations: int, t0: float, cooling: float, t_min: float) -> np.ndarray:
    """T at every step: ``t0``, then ``max(T * cooling, t_min)`` after each step (float64)."""
    temps = np.empty(iterations, dtype=np.float64)
    t = float(t0)
    for i in range(iterations):
        temps[i] = t
        t = max(t * cooling, t_min)
    return temps


def _accepts(delta: float, u: float, temp: float) -> bool:
    """Metropolis: better always, worse with probability exp(-delta / T)."""
    return delta < 0 or u < math.exp(-delta / temp)


def _proposals(env: Env, relocate: Callable, current: State, seeds: np.ndarray) -> list[State]:
    """One proposal per step seed, each from ``current`` (``Generator(PCG64(seed))`` is
    ``default_rng(seed)``'s stream, a third cheaper to make)."""
    return [relocate(current, np.random.Generator(np.random.PCG64(int(s)))) for s in seeds]


def _walk(
    env: Env, estimator, state: State, iterations: int, rng, max_batch: int
) -> tuple[State, np.ndarray, float, int, list[State]]:
    """The Markov chain: (lowest-estimate state, trace, initial estimate, moves, accepted).

    Step ``i`` proposes ``env.relocate(current, rng_i)`` with its own generator and accepts it
    with uniform ``u_i`` (both drawn up front), so the proposals of the steps ahead can be
    scored in one batch: while every proposal of a block is rejected the current state stays,
    and after the first acceptance the rest of the block is recomputed (the same chain as one
    step at a time). Blocks grow 1, 2, 4, ... up to ``max_batch`` and start over after a move.
    """
    relocate = getattr(env, "relocate", None)
    if relocate is None:
        raise AntplanError(f"preparation method 'anneal': the {env.domain} env has no relocate")
    seeds = rng.integers(0, 2**63 - 1, size=iterations)
    uniforms = rng.random(iterations)
    temps = _schedule(iterations, ANNEAL_T0, ANNEAL_COOLING, ANNEAL_T_MIN)
    current = state
    value = initial = float(np.asarray(estimator(env, [state]), dtype=np.float64)[0])
    best, best_value, trace, moves, accepted = state, value, np.empty(iterations), 0, []
    i, block = 0, 1
    while i < iterations:
        props = _proposals(env, relocate, current, seeds[i : i + block])
        energy = np.asarray(estimator(env, props), dtype=np.float64).reshape(-1)
        moved = False
        for j, prop in enumerate(props):
            if _accepts(float(energy[j]) - value, float(uniforms[i]), float(temps[i])):
                env.check_state(prop)  # a proposal the simulator rejects is a domain bug
                moves += prop != current
                current, value, moved = prop, float(energy[j]), True
                accepted.append(prop)
                if value < best_value:
                    best, best_value = prop, value
            trace[i] = value
            i += 1
            if moved:
                break
        block = 1 if moved else min(2 * block, max_batch)
    return best, trace, initial, moves, accepted


def _plan_to(env: Env, planner: Planner, start: State, target: State) -> tuple[tuple, int, State]:
    """An optimal plan from ``start`` to ``target``'s exact goal, replayed and validated."""
    goal = env.state_goal(target)
    result = planner.solve(env, start, goal)
    if not result.solved:
        raise AntplanError(
            f"environment {env.seed}: no plan to a prepared state ({result.status.name.lower()})"
        )
    actions = tuple(tuple(a) for a in result.actions)
    trace = validate(env, start, actions, goal)
    return actions, int(trace.cost), trace.end


def _route(
    env: Env, planner: Planner, start: State, target: State, leg: int
) -> tuple[tuple, int, State]:
    """A plan from ``start`` to ``target``: optimal legs between the env's stepping stones
    (``stepping_stones(start, target, leg)``; without them, one optimal plan)."""
    stones = getattr(env, "stepping_stones", None)
    legs = stones(start, target, leg) if stones is not None else [target]
    actions: list[Action] = []
    cost, here = 0, start
    for stone in legs:
        part, c, here = _plan_to(env, planner, here, stone)
        actions += part
        cost += c
    return tuple(actions), cost, here


def anneal(
    env: Env,
    state: State,
    estimator,
    iterations: int = ANNEAL_ITERATIONS,
    rng: np.random.Generator | None = None,
    *,
    planner: Planner | None = None,
    max_batch: int = 32,
    walk_cost: bool = False,
    leg: int = ANNEAL_LEG,
) -> Preparation:
    """Simulated annealing from ``state`` on ``estimator(env, states)`` (the follow-up's).

    Each of ``iterations`` steps proposes ``env.relocate(current, rng)`` (one random object to
    a random container) and accepts it if the estimate drops, else with probability
    exp(-delta / T); T starts at 1000 and is multiplied by 0.99 after every step, floored at 1.
    The result is the lowest-estimate state visited (never worse than ``state`` by the
    estimate; the follow-up keeps the last one), reached from ``state`` by optimal plans
    between the env's stepping stones (at most ``leg`` relocated objects each; one optimal
    plan when the env has none or the change is small): ``cost`` bounds the optimal
    preparation cost from above (one exact plan for 10 relocated objects exhausts the
    restaurant's A*). The robot ends where the plan ends. The follow-up teleports (charges
    nothing); ``walk_cost=True`` also plans every accepted move in turn. ``rng`` defaults to
    seed 0; the same seed gives the same preparation.
    """
    if iterations < 0:
        raise AntplanError(f"preparation iterations: expected >= 0, got {iterations}")
    if max_batch < 1:
        raise AntplanError(f"annealing max_batch: expected >= 1, got {max_batch}")
    if leg < 1:
        raise AntplanError(f"annealing leg: expected >= 1, got {leg}")
    if planner is None:
        from antplan.planning import get_planner

        planner = get_planner(domain=env.domain)
    if rng is None:
        rng = np.random.default_rng(np.random.SeedSequence([0, _ANNEAL_TAG]))
    best, trace, initial, moves, accepted = _walk(env, estimator, state, iterations, rng, max_batch)
    actions, cost, end = _route(env, planner, state, best, leg)
    walked = None
    if walk_cost:
        walked, here = 0, state
        for target in accepted:
            _, c, here = _plan_to(env, planner, here, target)
            walked += c
    return Preparation(end, actions, cost, trace, initial, moves, "anneal", walked)
