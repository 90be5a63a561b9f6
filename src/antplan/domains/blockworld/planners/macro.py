"""Pure-Python optimal planner over pick-and-place macro steps (the reference for the C++ one).

Because move costs are metric (triangle inequality), every optimal plan of the blockworld PDDL
domain can be written as macro steps "move to a block, pick it, move to a free location, place
it" (the first step is "move, place" when a block is held initially); see docs/native-planner.md
for the argument. :class:`MacroPlanner` searches that space plainly: full states
``(blocks, robot, held)``, every macro step as a successor (no pruning), A* with the admissible
heuristic ``h = 2c * (u + v) + max_x [d(robot, l_x) + d(l_x, T_x)]`` (``u`` goal blocks off
target, ``v`` other blocks sitting on the single target location of such a block: each of these
must be picked and placed at least once; ``c`` the pick/place cost, ``T_x`` the target locations
of block ``x``, which the robot must reach after visiting ``l_x``), or ``h = 0`` (Dijkstra,
``heuristic=False``). It is slow but obviously right, and the test oracle of the native planner.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Sequence

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Goal, PlanResult, Status
from antplan.domains.blockworld.world import Env, State

Macro = tuple[int, int]
"""One macro step ``(from, to)``: pick the block at location ``from`` and place it at ``to``;
``from = -1`` places the block held in the start state."""


def goal_targets(env: Env, goal: Goal) -> tuple[dict[int, frozenset[int]], bool]:
    """Per goal block its target locations, and whether the goal needs an empty hand."""
    spec = env.goal_spec(goal)
    targets = {b: frozenset(env.regions[r].locations) for b, r in spec.region.items()}
    for b, loc in spec.at.items():
        targets[b] = targets.get(b, frozenset({loc})) & {loc}
    return targets, spec.hand_empty


def _names(env: Env) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """Place names, region name of every location, block names (cached in ``env.memo``)."""
    names = env.memo.get("macro.names")
    if names is None:
        names = (
            env.place_names,
            tuple(env.regions[loc.region].name for loc in env.locations),
            tuple(b.name for b in env.blocks),
        )
        env.memo["macro.names"] = names
    return names


def expand_macros(env: Env, state: State, macros: Sequence[Macro]) -> tuple[Action, ...]:
    """The primitive PDDL actions of a macro plan: move, pick, move, place (zero moves skipped)."""
    names, region, block = _names(env)
    where = {loc: b for b, loc in enumerate(state.blocks) if loc >= 0}
    robot, held = state.robot, state.held
    actions: list[Action] = []
    for a, b in macros:
        if a >= 0:
            if held >= 0 or a not in where:
                raise AntplanError(f"macro plan: nothing to pick at {names[a]}")
            held = where.pop(a)
            if robot != a:
                actions.append(("move", names[robot], names[a]))
                robot = a
            actions.append(("pick", block[held], names[a], region[a]))
        if held < 0 or b in where:
            raise AntplanError(f"macro plan: cannot place at {names[b]}")
        if robot != b:
            actions.append(("move", names[robot], names[b]))
            robot = b
        actions.append(("place", block[held], names[b], region[b]))
        where[b], held = held, -1
    return tuple(actions)


class MacroPlanner:
    """Optimal pure-Python A* over macro steps: ``solve(env, state, goal) -> PlanResult``.

    ``heuristic=False`` runs uniform-cost search (h = 0), the most plainly correct oracle.
    """

    name = "python"
    capabilities = Capability.SOLVE

    def __init__(self, heuristic: bool = True):
        self.heuristic = bool(heuristic)

    def __repr__(self) -> str:
        return f"MacroPlanner(heuristic={self.heuristic})"

    def solve(self, env: Env, state: State, goal: Goal) -> PlanResult:
        """Plan optimally from ``state`` to ``goal`` (raises AntplanError on bad input)."""
        t0 = time.perf_counter()
        env.check_state(state)
        targets, hand_empty = goal_targets(env, goal)
        c = int(env.config.pick_place_cost)
        d = [[int(x) for x in row] for row in env.move_cost]
        is_goal = _goal_test(targets, hand_empty)
        h = _heuristic(env, targets, c, d) if self.heuristic else _zero
        start = (state.blocks, state.robot, state.held)
        goal_node, best, parent, expanded = _astar(start, env.n_locations, c, d, is_goal, h)
        stats = {"expanded": expanded, "seconds": time.perf_counter() - t0}
        if goal_node is None:
            return PlanResult(Status.UNSOLVABLE, stats=stats)
        macros: list[Macro] = []
        node = goal_node
        while node in parent:
            node, m = parent[node]
            macros.append(m)
        macros.reverse()
        stats["macros"] = len(macros)
        return PlanResult(Status.SOLVED, best[goal_node], expand_macros(env, state, macros), stats)


Node = tuple[tuple[int, ...], int, int]
"""A search state ``(blocks, robot, held)``."""


def _zero(blocks: tuple[int, ...], robot: int) -> int:
    return 0


def _goal_test(targets: dict[int, frozenset[int]], hand_empty: bool):
    """``is_goal(blocks, held)``: every goal block in its target set (and the hand empty)."""

    def is_goal(blocks: tuple[int, ...], held: int) -> bool:
        if hand_empty and held >= 0:
            return False
        return all(blocks[b] in ts for b, ts in targets.items())

    return is_goal


def _heuristic(env: Env, targets: dict[int, frozenset[int]], c: int, d: list[list[int]]):
    """``h(blocks, robot)``, the admissible bound of the module docstring (hand empty)."""
    # Per goal block and location: cheapest move into the block's target set.
    carry = {
        b: [min(d[loc][t] for t in ts) for loc in range(env.n_locations)]
        for b, ts in targets.items()
    }
    single = {b: next(iter(ts)) for b, ts in targets.items() if len(ts) == 1}

    def h(blocks: tuple[int, ...], robot: int) -> int:
        off = {b for b, ts in targets.items() if blocks[b] not in ts}
        if not off:
            return 0
        # The block on the single target location of an off-target goal block must move too.
        occupant = {loc: x for x, loc in enumerate(blocks)}
        blockers = sum(1 for b, t in single.items() if b in off and occupant.get(t, b) not in off)
        travel = max(d[robot][blocks[b]] + carry[b][blocks[b]] for b in off)
        return 2 * c * (len(off) + blockers) + travel

    return h


def _astar(start: Node, n_loc: int, c: int, d: list[list[int]], is_goal, h):
    """A* over macro steps: ``(goal node or None, best g per node, parent links, expanded)``."""
    best = {start: 0}
    parent: dict[Node, tuple[Node, Macro]] = {}
    tie = itertools.count()
    # The start may hold a block (h would read location -1): use h = 0 there.
    open_list = [(0, next(tie), 0, start)]
    expanded = 0
    while open_list:
        _, _, g, node = heapq.heappop(open_list)
        if g > best[node]:
            continue
        blocks, robot, held = node
        if is_goal(blocks, held):
            return node, best, parent, expanded
        expanded += 1
        occupied = {loc for loc in blocks if loc >= 0}
        free = [loc for loc in range(n_loc) if loc not in occupied]
        if held >= 0:
            moves = [(held, -1, b, d[robot][b] + c) for b in free]
        else:
            moves = [
                (x, a, b, d[robot][a] + d[a][b] + 2 * c) for x, a in enumerate(blocks) for b in free
            ]
        for x, a, b, cost in moves:
            nb = blocks[:x] + (b,) + blocks[x + 1 :]
            succ = (nb, b, -1)
            g2 = g + cost
            if g2 < best.get(succ, g2 + 1):
                best[succ] = g2
                parent[succ] = (node, (a, b))
                heapq.heappush(open_list, (g2 + h(nb, b), next(tie), g2, succ))
    return None, best, parent, expanded
