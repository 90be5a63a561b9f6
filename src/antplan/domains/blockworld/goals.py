"""Alternate goal states of a task (paper Alg. 1, ``SetOfAlternateGoalStates``).

Given the myopic (task-optimal) plan pi from s0, the candidates G_tau are every injective
placement of the blocks pi manipulated (picked at least once) onto the locations not held by the
blocks it did not manipulate, kept only if the resulting state satisfies the task. The blocks pi
left alone stay where they are, so G_tau always contains pi's own end state (listed first).

Robot. An exact goal state fixes the blocks only; the plan reaching it ends where it places its
last block. A candidate's ``robot`` is therefore set to the candidate location of the block pi
placed last (for pi's own end state this is exactly where pi ends). This place is only used by a
learned estimator that looks at the robot; the A.P. planner executes the plan to the chosen
candidate and continues from the end state that plan actually reaches, and the oracle scores
candidates at those actual end states (:mod:`antplan.anticipation.planners`).

Cap. Tasks with many manipulated blocks can have a huge G_tau (k blocks onto f free locations is
f!/(f-k)!). Beyond the caller's ``limit`` placements (the A.P. planners pass
``antplan.anticipation.planners.MAX_CANDIDATES``) we keep pi's end state plus ``limit - 1``
distinct placements drawn by a random generator seeded from the environment seed, the start
state and the task (deterministic, same inputs -> same list).

:meth:`Env.alternate_goal_states <antplan.domains.blockworld.world.Env.alternate_goal_states>`
is the protocol's entry point; it calls :func:`manipulated_blocks` and
:func:`alternate_goal_states`.
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Iterator, Sequence

import numpy as np

from antplan.core.types import Action
from antplan.domains.blockworld.tasks import Task
from antplan.domains.blockworld.world import Env, State

_REGIONS = "blockworld.location_regions"


def manipulated_blocks(env: Env, actions: Sequence[Action]) -> list[int]:
    """Indices of the blocks ``actions`` pick, ordered by their last ``place``."""
    order: list[int] = []
    for action in actions:
        verb = action[0].lower()
        if verb == "place":
            b = env.block(action[1])
            if b in order:
                order.remove(b)
            order.append(b)
        elif verb == "pick":
            b = env.block(action[1])
            if b not in order:
                order.append(b)
    return order


def _allowed(env: Env, task: Task, moving: Sequence[int], free: Sequence[int]) -> list[list[int]]:
    """For each moving block, the free locations where it may go without breaking the task."""
    target = {env.block(b): env.region(r) for b, r in task.directives}
    region = env.memo.get(_REGIONS)
    if region is None:  # plain ints: indexing the numpy array per location is slow
        region = env.memo[_REGIONS] = tuple(env.location_region.tolist())
    return [
        [loc for loc in free if region[loc] == target[b]] if b in target else list(free)
        for b in moving
    ]


def _enumerate(allowed: list[list[int]]) -> Iterator[tuple[int, ...]]:
    """Every injective choice of one location per block from its allowed list (lexicographic)."""
    n = len(allowed)
    if n and all(a == allowed[0] for a in allowed):  # no block constrained: the same order
        return itertools.permutations(allowed[0], n)
    if 1 <= n <= 3:  # the usual sizes, as plain nested loops (the same order as the recursion)
        return _enumerate_small(allowed)
    chosen: list[int] = []
    used: set[int] = set()

    def rec(i: int) -> Iterator[tuple[int, ...]]:
        if i == n:
            yield tuple(chosen)
            return
        for loc in allowed[i]:
            if loc not in used:
                used.add(loc)
                chosen.append(loc)
                yield from rec(i + 1)
                chosen.pop()
                used.discard(loc)

    return rec(0)


def _enumerate_small(allowed: list[list[int]]) -> Iterator[tuple[int, ...]]:
    """:func:`_enumerate` for one to three blocks."""
    if len(allowed) == 1:
        return ((a,) for a in allowed[0])
    if len(allowed) == 2:
        a0, a1 = allowed
        return ((a, b) for a in a0 for b in a1 if b != a)
    a0, a1, a2 = allowed
    return ((a, b, c) for a in a0 for b in a1 if b != a for c in a2 if c != a and c != b)


def _sample(
    allowed: list[list[int]], count: int, rng: np.random.Generator, exclude: tuple[int, ...]
) -> list[tuple[int, ...]]:
    """Up to ``count`` distinct random injective placements (most constrained blocks first)."""
    order = sorted(range(len(allowed)), key=lambda i: len(allowed[i]))
    found: set[tuple[int, ...]] = set()
    for _ in range(50 * count):
        if len(found) >= count:
            break
        used: set[int] = set()
        pick = [0] * len(allowed)
        for i in order:
            options = [loc for loc in allowed[i] if loc not in used]
            if not options:
                break
            pick[i] = options[int(rng.integers(len(options)))]
            used.add(pick[i])
        else:
            placement = tuple(pick)
            if placement != exclude:
                found.add(placement)
    return sorted(found)


def _with(state: State, moving: Sequence[int], placement: tuple[int, ...], robot: int) -> State:
    blocks = list(state.blocks)
    for b, loc in zip(moving, placement, strict=True):
        blocks[b] = loc
    return State(tuple(blocks), robot)


def alternate_goal_states(
    env: Env,
    state0: State,
    task: Task,
    plan_end_state: State,
    manipulated: Sequence[int],
    limit: int,
) -> list[State]:
    """G_tau of Alg. 1: pi's end state first, then the other placements that satisfy ``task``,
    at most ``limit`` states in all (see the module docstring for the cap).

    ``manipulated`` are the block indices pi picked, in the order of :func:`manipulated_blocks`
    (the last one decides the candidates' robot place). Every returned state satisfies the task,
    has an empty hand, and agrees with ``state0`` on the blocks pi did not manipulate.
    """
    moving = list(dict.fromkeys(int(b) for b in manipulated))
    if not moving:
        return [plan_end_state]
    moving_set = set(moving)
    held = {loc for b, loc in enumerate(state0.blocks) if b not in moving_set}
    free = [loc for loc in range(env.n_locations) if loc not in held]
    allowed = _allowed(env, task, moving, free)
    mine = tuple(plan_end_state.blocks[b] for b in moving)
    last = len(moving) - 1

    out = [plan_end_state]
    placements: list[tuple[int, ...]] = []
    capped = False
    for placement in _enumerate(allowed):
        if placement == mine:
            continue
        placements.append(placement)
        if len(placements) >= limit:
            capped = True
            break
    if capped:
        key = f"{env.seed}|{state0.blocks}|{state0.robot}|{task}".encode()
        rng = np.random.default_rng(zlib.crc32(key))
        placements = _sample(allowed, limit - 1, rng, mine)
    out += [_with(state0, moving, p, p[last]) for p in placements]
    return out
