"""The restaurant's slow, obviously right exact planner (registry name ``python``).

A* over primitive states that asks the env only three things: ``applicable_actions``,
``apply`` and ``satisfies``. It shares nothing with the C++ planner (no macro steps, no pruning)
and is the oracle where Fast Downward is too slow; it is practical only for plans of a few steps.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Hashable

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Goal, PlanningEnv, PlanResult, Status
from antplan.domains.restaurant.model import (
    COFFEE_MACHINE,
    CONTAINER_INDEX,
    COUNTERTOP,
    DISHWASHER,
    FILL,
    FOUNTAIN,
    JARS,
    OBJECT_INDEX,
)

_ACTION_OF = {"has-water": 50, "has-coffee": 50, "clean": 200}
"""The cheapest action that makes the atom true: refill (fill is dearer), make-coffee, wash."""


def lower_bound(state, goal: Goal, move_cost=None) -> int:
    """An admissible estimate. Each unmet atom below needs its own distinct action(s), each at
    least this dear: (at o c) a place of o (100) and a pick of o unless held (100); (has-water
    o) a fill or refill of o (50); (has-coffee o) a make-coffee of o (50); (clean o) a wash of o
    (200); (spread-applied) / (in-bowl) their recipe (100). Water enters only by fill (1000; a
    refill needs a jar already holding water): with no jar of water, one of those is a fill.
    Only a clean object is filled: unmet (has-water o) with o dirty needs a wash of o (200).
    With ``move_cost``, plus the moves: the robot must still visit every place of
    :func:`places_to_visit`, so it moves at least as far as the farthest (moves are metric)."""
    h = 0
    visit = places_to_visit(state, goal) if move_cost is not None else ()
    if visit:
        h += max(int(move_cost[state.robot][c]) for c in visit)
    thirsty = [OBJECT_INDEX[a[1]] for a in goal.atoms if a[0] == "has-water"]
    thirsty = [o for o in thirsty if not state.water >> o & 1]
    if thirsty:
        h += 0 if state.water & JARS else FILL - 50
        h += sum(200 for o in thirsty if state.dirty >> o & 1 and not _in(goal, "clean", o))
    for atom in goal.atoms:
        pred = atom[0]
        if pred == "at":
            o = OBJECT_INDEX[atom[1]]
            if state.where[o] != CONTAINER_INDEX[atom[2]]:
                h += 100 if state.held == o else 200
        elif pred in _ACTION_OF:
            o = OBJECT_INDEX[atom[1]]
            mask = {"has-water": state.water, "has-coffee": state.coffee}.get(pred)
            unmet = (not mask >> o & 1) if mask is not None else bool(state.dirty >> o & 1)
            h += _ACTION_OF[pred] if unmet else 0
        elif pred == "spread-applied":
            h += 0 if state.sandwich else 100
        elif pred == "in-bowl":
            h += 0 if state.fruit else 100
    return h


def _in(goal: Goal, pred: str, o: int) -> bool:
    return any(a[0] == pred and OBJECT_INDEX[a[1]] == o for a in goal.atoms if len(a) == 2)


def places_to_visit(state, goal: Goal) -> set[int]:
    """Containers the rest of any plan visits: an unmet (at o c)'s c and o's place, the
    fountain for unmet has-water with no jar of water (the dishwasher too if the object is
    dirty), the machine for unmet has-coffee, the dishwasher for unmet clean, the countertop for
    an unmet recipe."""
    out = set()
    for atom in goal.atoms:
        pred = atom[0]
        if pred == "at":
            o, c = OBJECT_INDEX[atom[1]], CONTAINER_INDEX[atom[2]]
            if state.where[o] != c:
                out.add(c)
                if state.where[o] >= 0:
                    out.add(state.where[o])
        elif pred == "has-water" and not (state.water >> OBJECT_INDEX[atom[1]] & 1):
            if not state.water & JARS:
                out.add(FOUNTAIN)
            if state.dirty >> OBJECT_INDEX[atom[1]] & 1:
                out.add(DISHWASHER)
        elif pred == "has-coffee" and not (state.coffee >> OBJECT_INDEX[atom[1]] & 1):
            out.add(COFFEE_MACHINE)
        elif pred == "clean" and state.dirty >> OBJECT_INDEX[atom[1]] & 1:
            out.add(DISHWASHER)
        elif (pred == "spread-applied" and not state.sandwich) or (
            pred == "in-bowl" and not state.fruit
        ):
            out.add(COUNTERTOP)
    return out


class ReferencePlanner:
    """Exact A* with :func:`lower_bound` over the env's own simulator; ``max_nodes`` caps the
    expansions (then OUT_OF_MEMORY)."""

    name = "python"
    capabilities = Capability.SOLVE

    def __init__(self, max_nodes: int = 200_000):
        if not isinstance(max_nodes, int) or isinstance(max_nodes, bool) or max_nodes < 1:
            raise AntplanError(f"python option 'max_nodes': expected >= 1, got {max_nodes!r}")
        self.max_nodes = max_nodes

    def __repr__(self) -> str:
        return f"ReferencePlanner(max_nodes={self.max_nodes})"

    def solve(self, env: PlanningEnv, state: Hashable, goal: Goal) -> PlanResult:
        """Optimal plan by A* with :func:`lower_bound` (with the env's ``move_cost``); each
        state is expanded at most once: the estimate is consistent (every action lowers it by at
        most its own cost)."""
        t0 = time.perf_counter()
        tie = itertools.count()
        best: dict = {state: 0}
        parent: dict = {state: None}
        cost = env.move_cost
        frontier = [(lower_bound(state, goal, cost), next(tie), 0, state)]
        expanded = 0
        while frontier:
            _, _, g, s = heapq.heappop(frontier)
            if g > best[s]:
                continue
            if env.satisfies(s, goal):
                stats = {"expanded": expanded, "seconds": time.perf_counter() - t0}
                return PlanResult(Status.SOLVED, g, _path(parent, s), stats)
            expanded += 1
            if expanded > self.max_nodes:
                stats = {"expanded": expanded, "message": f"node limit {self.max_nodes}"}
                return PlanResult(Status.OUT_OF_MEMORY, stats=stats)
            for action in env.applicable_actions(s):
                t, c = env.apply(s, action)
                if g + c < best.get(t, g + c + 1):
                    best[t] = g + c
                    parent[t] = (s, action)
                    h = lower_bound(t, goal, cost)
                    heapq.heappush(frontier, (g + c + h, next(tie), g + c, t))
        return PlanResult(Status.UNSOLVABLE, stats={"expanded": expanded})


def _path(parent: dict, s) -> tuple[Action, ...]:
    out = []
    while parent[s] is not None:
        s, action = parent[s]
        out.append(tuple(action))
    return tuple(reversed(out))
