"""The restaurant's slow, obviously right exact planner (registry name ``python``).

A* over primitive states that asks the env only three things: ``applicable_actions``,
``apply`` and ``satisfies``. It shares nothing with the C++ planner (no macro steps, no
heuristic tables) and is the oracle where Fast Downward is too slow; it is practical only for
plans of a few steps, or, with ``reduce=True``, for crowded states whose crowd the goal does
not need (:func:`inert_objects`): a ``clear`` of twelve objects takes milliseconds.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Hashable
from itertools import permutations

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability, Goal, PlanningEnv, PlanResult, Status
from antplan.domains.restaurant.model import (
    APPLE,
    BOWL,
    BREAD,
    COFFEE_MACHINE,
    CONTAINER_INDEX,
    COUNTERTOP,
    DISHWASHER,
    DRINKWARE,
    FILL,
    FILLABLE,
    FOUNTAIN,
    GRINDS,
    JARS,
    KNIFE,
    N_CONTAINERS,
    OBJECT_INDEX,
    SPREAD,
)


def lower_bound(state, goal: Goal, move_cost=None) -> int:
    """A consistent admissible estimate (every action lowers it by at most its own cost):
    the actions the rest of any plan must still contain, per object and for the tank, plus
    (with ``move_cost``) the moves: at least those to the places it must still visit
    (:func:`_travel`), and at least the carries (:func:`_carry`).

    Per object o, R(o) is the set of containers o must still stand on: its (at o c) container;
    the dishwasher if o is dirty and must be clean (a clean atom, or unmet has-water or
    has-coffee, which need a clean vessel, or the knife or bowl of a recipe still to make); the
    coffee machine if o still needs a make-coffee (unmet has-coffee, or unmet dirty of a cup or
    mug: nothing else dirties one), and for the grinds while any make-coffee is still needed;
    the countertop for the bread and spread (resp. apple and bowl) of an unmade sandwich (fruit
    bowl). Each container of R(o) but the one o stands on needs a place of o (100), and each
    place but one while o is held a pick (100); with (hand-free), a held object, or one on a
    container the goal wants clear, needs at least one place. Then a wash (200) per object that
    must be clean and is dirty; a make-coffee (50) per cup/mug that needs one, one more if the
    goal wants the tank dry and it holds water; a pour (200) per make-coffee the tank cannot
    serve now, plus one for (machine-water) after them; a fill or refill (50) per unmet
    has-water and per pour no vessel holds water for now, the first a fill (1000) unless a jar
    holds water; 100 per recipe still to make. The knife of a recipe still to make must be picked
    (unless held) and, with (hand-free), put down after it."""
    n = _needs(state, goal)
    h = sum(_handling(state, n, o) for o in range(len(state.where)))
    h += 200 * n.washes + 50 * n.coffees + 200 * n.pours + 100 * n.recipes
    if n.acquisitions:
        h += 50 * n.acquisitions + (0 if state.water & JARS else FILL - 50)
    if move_cost is not None:
        travel = _travel(move_cost, state.robot, sorted(places_to_visit(state, goal, n)))
        carry = sum(_carry(move_cost, state, n, o) for o in range(len(state.where)))
        h += max(travel, carry)
    return h


def _carry(d, state, n: _Need, o: int) -> int:
    """A lower bound on the moves the rest of any plan makes while holding o (the robot holds
    one object at a time, so these are disjoint for different objects): o goes from where it is
    through every container it must still stand on, ending on its (at o c) container if it has
    one (the cheapest such order); when it must just be put down, to the nearest container the
    goal does not want clear."""
    c = state.where[o]
    at = state.robot if c == -1 else c
    rest = n.must[o] - {c}
    if rest:
        end = n.end[o]
        last = () if end < 0 or (end not in rest and end != c) else (end,)
        mid = [r for r in rest if r != end]
        return min(_path_length(d, at, (*order, *last)) for order in permutations(mid))
    if _places(state, n, o) and n.spec.clear >> at & 1:
        return min(int(d[at][y]) for y in range(N_CONTAINERS) if not n.spec.clear >> y & 1)
    return 0


def _path_length(d, start: int, stops) -> int:
    total, here = 0, start
    for c in stops:
        total, here = total + int(d[here][c]), c
    return total


def _travel(d, robot: int, visit: list[int]) -> int:
    """A lower bound on moving from ``robot`` through every place of ``visit``: for each place
    or pair of places, the cheaper order of reaching them (max over those)."""
    reach = [int(d[robot][c]) for c in visit]
    best = max(reach, default=0)
    for i, u in enumerate(visit):
        for j in range(i + 1, len(visit)):
            best = max(best, min(reach[i], reach[j]) + int(d[u][visit[j]]))
    return best


class _Need:
    """What the rest of any plan must do from one state (:func:`lower_bound`)."""

    __slots__ = (
        "spec",
        "must",
        "end",
        "washes",
        "coffees",
        "pours",
        "acquisitions",
        "recipes",
        "knife",
    )

    def __init__(self, spec, must, washes, coffees, pours, acquisitions, recipes):
        self.spec, self.must, self.washes, self.coffees = spec, must, washes, coffees
        self.pours, self.acquisitions, self.recipes = pours, acquisitions, recipes
        self.knife = recipes > 0  # the knife must still be held at the countertop
        self.end = [-1] * len(must)  # each object's (at o c) container, -1 if none
        for o, c in spec.at:
            self.end[o] = c


def _needs(state, goal: Goal) -> _Need:
    spec = _spec(goal)
    brew = spec.coffee & ~state.coffee | spec.dirty & DRINKWARE & ~state.dirty
    coffees = bin(brew).count("1")
    if spec.machine is False and state.machine_water and not coffees:
        coffees = 1  # only a make-coffee dries the tank
    pours = max(0, coffees + (spec.machine is True) - state.machine_water)
    thirsty = spec.water & ~state.water
    acquisitions = bin(thirsty).count("1") + max(0, pours - bin(state.water & FILLABLE).count("1"))
    sandwich, fruit = spec.sandwich and not state.sandwich, spec.fruit and not state.fruit
    clean = spec.clean | thirsty | brew
    clean |= (1 << KNIFE if sandwich or fruit else 0) | (1 << BOWL if fruit else 0)
    must: list[set[int]] = [set() for _ in state.where]
    for o, c in spec.at:
        must[o].add(c)
    for o in range(len(state.where)):
        if clean >> o & 1 and state.dirty >> o & 1:
            must[o].add(DISHWASHER)
        if brew >> o & 1:
            must[o].add(COFFEE_MACHINE)
    if coffees:
        must[GRINDS].add(COFFEE_MACHINE)
    for o in (BREAD, SPREAD) if sandwich else ():
        must[o].add(COUNTERTOP)
    for o in (APPLE, BOWL) if fruit else ():
        must[o].add(COUNTERTOP)
    washes = bin(clean & state.dirty).count("1")
    return _Need(spec, must, washes, coffees, pours, acquisitions, int(sandwich) + int(fruit))


def _places(state, n: _Need, o: int) -> int:
    """The places of o the rest of any plan contains (at least)."""
    c = state.where[o]
    places = len(n.must[o] - {c})
    if not places and n.spec.hand_free and (c == -1 or n.spec.clear >> c & 1):
        return 1
    if o == KNIFE and n.knife and n.spec.hand_free:
        return max(places, 1)  # it will be held for the recipe, then put down
    return places


def _handling(state, n: _Need, o: int) -> int:
    """100 per place and per pick of o the rest of any plan contains (at least)."""
    places = _places(state, n, o)
    picks = max(0, places - (state.held == o))
    if o == KNIFE and n.knife and state.held != o:
        picks = max(picks, 1)  # the recipe needs it in hand
    return 100 * (places + picks)


def _spec(goal: Goal):
    from antplan.domains.restaurant.goals import parse_goal

    spec = _SPECS.get(goal)
    if spec is None:
        if len(_SPECS) > 10_000:
            _SPECS.clear()
        spec = _SPECS[goal] = parse_goal(goal)
    return spec


_SPECS: dict = {}


def places_to_visit(state, goal: Goal, n: _Need | None = None) -> set[int]:
    """Containers the rest of any plan visits: for every object with a place still to make,
    the containers it must still stand on and the one it stands on (to pick it); the fountain
    for a fill or refill with no jar of water; the coffee machine for a make-coffee or a pour;
    the countertop for a recipe. Each leaves the set only by an action there, with the robot
    there."""
    n = _needs(state, goal) if n is None else n
    out: set[int] = set()
    for o, c in enumerate(state.where):
        if _places(state, n, o):
            out |= n.must[o]
            if c >= 0:
                out.add(c)
    if n.acquisitions and not state.water & JARS:
        out.add(FOUNTAIN)
    if n.coffees or n.pours:
        out.add(COFFEE_MACHINE)
    if n.recipes:
        out.add(COUNTERTOP)
    return out


def inert_objects(spec) -> int:
    """The objects (bit mask) that no plan needs to act on for the goal ``spec`` (a
    :class:`~antplan.domains.restaurant.world.GoalSpec`), except to carry them off a container
    it wants clear: those in no goal atom that no action the goal may need reads. Water is
    needed for has-water (a jar refills), and for has-coffee, machine-water or a dirty cup/mug
    (coffee dirties; any fillable carries water to the tank); coffee for has-coffee, a dirty
    cup/mug or machine-dry (the grinds; any cup/mug can take the tank's water); the sandwich
    for spread-applied or a dirty knife (bread, spread, knife); the fruit bowl for in-bowl or a
    dirty bowl or knife (apple, bowl, knife). An inert object's own facts are read by no atom
    and no such action, so a plan stays one (and no dearer) without its actions, except a pick
    off a wanted-clear container and the place that follows it."""
    roles = spec.water | spec.coffee | spec.empty | spec.clean | spec.dirty
    roles |= sum(1 << o for o, _ in spec.at)
    tank = bool(spec.coffee) or spec.machine is True or bool(spec.dirty & DRINKWARE)
    if spec.water or tank:
        roles |= JARS
    if tank:
        roles |= FILLABLE
    if spec.coffee or spec.dirty & DRINKWARE or spec.machine is False:
        roles |= 1 << GRINDS | (DRINKWARE if spec.machine is False else 0)
    knife = spec.dirty >> KNIFE & 1
    if spec.sandwich or knife:
        roles |= 1 << BREAD | 1 << SPREAD | 1 << KNIFE
    if spec.fruit or knife or spec.dirty >> BOWL & 1:
        roles |= 1 << APPLE | 1 << BOWL | 1 << KNIFE
    return (1 << len(OBJECT_INDEX)) - 1 & ~roles


class _Reduction:
    """Inert objects (:func:`inert_objects`) as interchangeable boxes: the key of a state
    forgets their own facts, where those off the wanted-clear containers stand, and which box
    is which (a count per wanted-clear container, whether a box is held); their only actions
    are a pick off a wanted-clear container and a place. States with one key have one cost to
    go (rename the boxes, drop the actions on the others), so A* may search the keys."""

    def __init__(self, spec):
        self.inert, self.clear = inert_objects(spec), spec.clear
        self.live = (1 << len(OBJECT_INDEX)) - 1 & ~self.inert

    def key(self, s) -> tuple:
        boxes = [0] * N_CONTAINERS
        where = []
        for o, c in enumerate(s.where):
            if not self.inert >> o & 1:
                where.append(c)
            elif c >= 0 and self.clear >> c & 1:
                boxes[c] += 1
        held = "box" if s.held >= 0 and self.inert >> s.held & 1 else s.held
        live = self.live
        flags = (s.dirty & live, s.water & live, s.coffee & live)
        return (*where, held, s.robot, *flags, s.machine_water, s.sandwich, s.fruit, *boxes)

    def allows(self, s, action) -> bool:
        """Whether ``action`` (applicable in ``s``) may be part of the reduced plan."""
        verb, args = action[0], action[1:]
        objs = [OBJECT_INDEX[a] for a in args if a in OBJECT_INDEX]
        if not any(self.inert >> o & 1 for o in objs):
            return True
        if verb == "pick":
            return bool(self.clear >> CONTAINER_INDEX[args[1]] & 1)
        return verb == "place"


class _Positions:
    """For a goal whose every atom but (at ...), (clear ...) and (hand-free) holds already: a
    plan stays one, and no dearer, without every action but move, pick and place (the others
    move nothing, free no hand and change only facts that already meet the goal), so only
    those are searched. Then no object's own facts change or matter, and objects with the same
    (at o c) container, or none, are interchangeable: the key is the robot and, per such class,
    the sorted places of its objects. An object with no (at ...) atom is as an inert one: picked
    only off a container the goal wants clear, and forgotten once off it."""

    def __init__(self, spec):
        target = dict(spec.at)
        self.clear = spec.clear
        self.label = [target.get(o, -1) for o in range(len(OBJECT_INDEX))]

    def key(self, s) -> tuple:
        groups: dict[int, list[int]] = {}
        for o, c in enumerate(s.where):
            free = self.label[o] < 0 and c >= 0 and not self.clear >> c & 1
            groups.setdefault(self.label[o], []).append(N_CONTAINERS if free else c)
        return (s.robot, *(tuple(sorted(groups[k])) for k in sorted(groups)))

    def allows(self, s, action) -> bool:
        verb = action[0]
        if verb == "pick" and self.label[OBJECT_INDEX[action[1]]] < 0:
            return bool(self.clear >> CONTAINER_INDEX[action[2]] & 1)
        return verb in ("move", "pick", "place")


def _flags_hold(spec, s) -> bool:
    """Whether every atom of ``spec`` but (at ...), (clear ...) and (hand-free) holds in s."""
    return not (
        spec.water & ~s.water
        or spec.coffee & ~s.coffee
        or spec.empty & (s.water | s.coffee)
        or spec.clean & s.dirty
        or spec.dirty & ~s.dirty
        or (spec.sandwich and not s.sandwich)
        or (spec.fruit and not s.fruit)
        or (spec.machine is not None and spec.machine != s.machine_water)
    )


class _Plain:
    """No reduction: the key is the state, every applicable action is allowed."""

    @staticmethod
    def key(s):
        return s

    @staticmethod
    def allows(s, action) -> bool:
        return True


def _dead(spec, s) -> bool:
    """No action removes coffee: a goal that wants water in, or nothing in, a vessel holding
    coffee is out of reach."""
    return bool((spec.water | spec.empty) & s.coffee)


def _reduction(spec, state):
    """:class:`_Positions` where it applies, else :class:`_Reduction`."""
    return _Positions(spec) if _flags_hold(spec, state) else _Reduction(spec)


class ReferencePlanner:
    """Exact A* with :func:`lower_bound` over the env's own simulator; ``max_nodes`` caps the
    expansions (then OUT_OF_MEMORY); ``reduce``: search the keys of :class:`_Positions` where
    it applies, else of :class:`_Reduction`."""

    name = "python"
    capabilities = Capability.SOLVE

    def __init__(self, max_nodes: int = 200_000, reduce: bool = False):
        if not isinstance(max_nodes, int) or isinstance(max_nodes, bool) or max_nodes < 1:
            raise AntplanError(f"python option 'max_nodes': expected >= 1, got {max_nodes!r}")
        if not isinstance(reduce, bool):
            raise AntplanError(f"python option 'reduce': expected true or false, got {reduce!r}")
        self.max_nodes, self.reduce = max_nodes, reduce

    def __repr__(self) -> str:
        return f"ReferencePlanner(max_nodes={self.max_nodes}, reduce={self.reduce})"

    def solve(self, env: PlanningEnv, state: Hashable, goal: Goal) -> PlanResult:
        """Optimal plan by A* with :func:`lower_bound` (with the env's ``move_cost``), states
        from which :func:`_dead` says the goal is out of reach left out; each
        key is expanded at most once: the estimate is consistent (every action lowers it by at
        most its own cost) and the same for states with one key (it reads no inert object)."""
        t0 = time.perf_counter()
        spec = env.goal_spec(goal)
        red = _reduction(spec, state) if self.reduce else _Plain()
        if _dead(spec, state):
            return PlanResult(Status.UNSOLVABLE, stats={"expanded": 0})
        tie = itertools.count()
        k0 = red.key(state)
        best: dict = {k0: 0}
        parent: dict = {k0: None}
        rep: dict = {k0: state}  # the state reached by the best path to each key
        cost = env.move_cost
        frontier = [(lower_bound(state, goal, cost), next(tie), 0, k0)]
        expanded = 0
        while frontier:
            _, _, g, k = heapq.heappop(frontier)
            if g > best[k]:
                continue
            s = rep[k]
            if env.satisfies(s, goal):
                stats = {"expanded": expanded, "seconds": time.perf_counter() - t0}
                return PlanResult(Status.SOLVED, g, _path(parent, k), stats)
            expanded += 1
            if expanded > self.max_nodes:
                stats = {"expanded": expanded, "message": f"node limit {self.max_nodes}"}
                return PlanResult(Status.OUT_OF_MEMORY, stats=stats)
            for action in env.applicable_actions(s):
                if not red.allows(s, action):
                    continue
                t, c = env.apply(s, action)
                if _dead(spec, t):
                    continue
                kt = red.key(t)
                if g + c < best.get(kt, g + c + 1):
                    best[kt], parent[kt], rep[kt] = g + c, (k, action), t
                    h = lower_bound(t, goal, cost)
                    heapq.heappush(frontier, (g + c + h, next(tie), g + c, kt))
        return PlanResult(Status.UNSOLVABLE, stats={"expanded": expanded})


def _path(parent: dict, s) -> tuple[Action, ...]:
    out = []
    while parent[s] is not None:
        s, action = parent[s]
        out.append(tuple(action))
    return tuple(reversed(out))
