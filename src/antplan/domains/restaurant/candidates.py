"""Candidate generators of the restaurant beyond Alg. 1 (issues 13 and 15).

* ``alg1``: Alg. 1 only (:mod:`antplan.domains.restaurant.goals`, the default).
* ``followup:K``: Alg. 1's candidates, then the follow-up's family-specific ones
  (RAIL-group/Task-Planning-Restaurant, ``planners/anticipatory_planner.py``), as edits of the
  myopic end state:

  - service (water/coffee at a table): also bring a jar, filled with water, to a container
    (every container x jar1, jar2);
  - solid (sandwich/fruit bowl at table T): re-place one of the objects that stood on T at the
    start, or the knife, onto any container, and if it is dirty also that placement washed;
  - cleaning (clean O): O (washed) onto any container;
  - clear (clear C): the objects that stood on C at the start, every combination of the other
    containers (the serving tables dropped too when that is more than 50 combinations);
  - organising: re-place one object at the robot's final place (not one the task names) onto
    another container.

  The follow-up plans each as "task and edit" and keeps it if the estimate drops; here every
  edit is a candidate state (the A.P. choice does the filtering). K combines up to K edits of
  distinct objects (``followup:1`` is the follow-up's, ``followup:0`` is Alg. 1); the clear
  family's edits already move every cleared object, so K > 1 adds nothing there. The cleaning
  and clear edits are mostly Alg. 1's own candidates already (Alg. 1 re-places what the plan
  carried): duplicates are dropped.
* ``wide:K``: Alg. 1's candidates, then for each of them every way of moving 1 to K objects that
  neither the task names nor the plan carried onto other containers (none the goal wants clear).

Every extra candidate satisfies the task (checked with ``Env.satisfies``), differs as an exact
goal (``state_goal``) from every earlier one, and has its robot at the container of the object
edited last. Caps: at most ``limit`` states in all, and at most :data:`FOLLOWUP_CAP` follow-up
extras (the follow-up's 50). Edits are enumerated in a fixed order; when the valid ones pass the
cap, that many distinct ones are drawn instead by a generator seeded from (env seed, start
state, task, generator), sorted (same inputs, same list).
"""

from __future__ import annotations

import functools
import itertools
import zlib
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np

from antplan.core.candidates import ALG1, GeneratorSpec, parse_generator
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

if TYPE_CHECKING:
    from antplan.domains.restaurant.tasks import Task
    from antplan.domains.restaurant.world import Env

GENERATORS: dict[str, tuple[int, str]] = {
    ALG1: (0, "Alg. 1: re-place the objects the myopic plan manipulated"),
    "followup": (1, "Alg. 1 plus the follow-up's family-specific candidates (K combined)"),
    "wide": (1, "Alg. 1 plus up to K relocations of objects the task does not name"),
}
"""Name -> (default K, description) of every restaurant candidate generator."""
FOLLOWUP_CAP = 50
"""Most follow-up extras per decision (the follow-up samples 50 of its candidates)."""
CLEAN, FILL = 1, 2
"""Flags of an assignment: wash the object; fill it (a jar) with water."""

Assignment = tuple[int, int, int]
"""``(object, container, flags)``: put the object there (and wash or fill it)."""
Edit = tuple[Assignment, ...]


def parse(text: str) -> GeneratorSpec:
    """The restaurant generator ``text`` names (one-line error otherwise)."""
    return parse_generator(text, GENERATORS)


def goal_key(s: State) -> tuple:
    """What ``Env.state_goal`` reads of a state: equal keys, equal exact goals."""
    return (s.where, s.held, s.dirty & m.WASHABLE, s.water, s.coffee, s.machine_water)


def apply_edit(end: State, edit: Edit) -> State:
    """``end`` with every assignment of ``edit`` done; the robot at the last one's container."""
    where, dirty, water = list(end.where), end.dirty, end.water
    for o, c, flags in edit:
        where[o] = c
        if flags & CLEAN:
            dirty &= ~(1 << o)
        if flags & FILL:
            water |= 1 << o
    return State(
        tuple(where),
        edit[-1][1],
        end.held,
        dirty,
        water,
        end.coffee,
        end.machine_water,
        end.sandwich,
        end.fruit,
    )


# -- the follow-up's edits, by family ----------------------------------------------------------
def _at(state: State, c: int) -> list[int]:
    return [o for o, here in enumerate(state.where) if here == c]


def _single_edits(state0: State, task: Task, end: State) -> list[Assignment]:
    """The one-object edits of the service, solid, cleaning and organising families."""
    from antplan.domains.restaurant.world import container, obj

    every = range(m.N_CONTAINERS)
    if task.family == "service":
        return [(j, c, FILL) for c in every for j in m.bits(m.JARS)]
    if task.family == "cleaning":
        return [(obj(task.args[0]), c, CLEAN) for c in every]
    if task.family == "solid":
        objects = list(dict.fromkeys([*_at(state0, container(task.args[0])), m.KNIFE]))
        out = []
        for o in objects:
            dirty = bool(m.WASHABLE >> o & 1 and end.dirty >> o & 1)
            for c in every:
                out += [(o, c, 0)] + ([(o, c, CLEAN)] if dirty else [])
        return out
    if task.family == "organising" and end.robot < m.N_CONTAINERS:
        named = obj(task.args[0])
        return [
            (o, c, 0) for o in _at(end, end.robot) if o != named for c in every if c != end.robot
        ]
    return []


def _clear_slots(state0: State, task: Task) -> list[list[Assignment]]:
    """Per object that stood on the cleared container, its assignments (the product space)."""
    from antplan.domains.restaurant.world import container

    cleared = container(task.args[0])
    objects = _at(state0, cleared)
    others = [c for c in range(m.N_CONTAINERS) if c != cleared]
    if len(others) ** len(objects) > FOLLOWUP_CAP:
        others = [c for c in others if c not in m.TABLES]
    return [[(o, c, 0) for c in others] for o in objects] if objects else []


class _Space:
    """A finite set of edits: every one in a fixed order, or one drawn at random."""

    def __init__(self, every: Callable[[], Iterator[Edit]], draw: Callable[..., Edit | None]):
        self.every, self.draw = every, draw


def _product_space(slots: list[list[Assignment]]) -> _Space:
    def draw(rng: np.random.Generator) -> Edit:
        return tuple(s[int(rng.integers(len(s)))] for s in slots)

    return _Space(
        lambda: (tuple(p) for p in itertools.product(*slots)) if slots else iter(()), draw
    )


def _combined_space(singles: Sequence[Assignment], k: int) -> _Space:
    """Edits of 1..k assignments of distinct objects (fewest first, then in list order)."""

    def every() -> Iterator[Edit]:
        for j in range(1, k + 1):
            for group in itertools.combinations(singles, j):
                if len({a[0] for a in group}) == j:
                    yield group

    by_object: dict[int, list[Assignment]] = {}
    for a in singles:
        by_object.setdefault(a[0], []).append(a)
    options = list(by_object.values())

    def draw(rng: np.random.Generator) -> Edit | None:
        if not options:
            return None
        j = int(rng.integers(1, min(k, len(options)) + 1))
        rows = [int(rng.integers(len(options)))] if j == 1 else rng.choice(len(options), j, False)
        return tuple(options[r][int(rng.integers(len(options[r])))] for r in sorted(rows))

    return _Space(every, draw)


def _wide_space(env: Env, task: Task, base: list[State], moved: set[int], k: int) -> _Space:
    """wide:K: 1..K objects the task does not name and the plan did not carry, elsewhere."""
    spec = env.goal_spec(task.goal(), check=False)
    named = {o for o, _ in spec.at}
    named |= set(m.bits(spec.water | spec.coffee | spec.empty | spec.clean | spec.dirty))
    named |= {m.BREAD} if spec.sandwich else set()
    named |= {m.APPLE, m.BOWL} if spec.fruit else set()
    free = [o for o in range(m.N_OBJECTS) if o not in named and o not in moved]
    open_ = [c for c in range(m.N_CONTAINERS) if not spec.clear >> c & 1]

    @functools.cache
    def space(i: int) -> _Space | None:
        b = base[i]
        singles = [(o, c, 0) for o in free if b.where[o] >= 0 for c in open_ if c != b.where[o]]
        return _combined_space(singles, k) if singles else None

    def every() -> Iterator[Edit]:
        for i in range(len(base)):
            for edit in space(i).every() if space(i) else ():
                yield ((-1, i, 0), *edit)  # a leading marker names the base state

    def draw(rng: np.random.Generator) -> Edit | None:
        i = int(rng.integers(len(base)))
        edit = space(i).draw(rng) if space(i) else None
        return None if edit is None else ((-1, i, 0), *edit)

    return _Space(every, draw)


def _candidate(base: list[State], end: State, edit: Edit) -> State:
    if edit[0][0] == -1:  # wide: an edit of base state edit[0][1]
        return apply_edit(base[edit[0][1]], edit[1:])
    return apply_edit(end, edit)


def _collect(
    env: Env, task: Task, base: list[State], space: _Space, room: int, key: bytes
) -> list[State]:
    """Up to ``room`` valid, new candidates of ``space``: all in order, or a seeded draw."""
    goal, seen = task.goal(), {goal_key(s) for s in base}
    found: dict[tuple, State] = {}
    for edit in space.every():
        cand = _candidate(base, base[0], edit)
        k = goal_key(cand)
        if k not in seen and k not in found and env.satisfies(cand, goal):
            found[k] = cand
            if len(found) > room:
                break
    if len(found) <= room:
        return list(found.values())
    rng = np.random.default_rng(zlib.crc32(key))
    found = {}
    for _ in range(50 * room):
        if len(found) >= room:
            break
        edit = space.draw(rng)
        if edit is None:
            continue
        cand = _candidate(base, base[0], edit)
        k = goal_key(cand)
        if k not in seen and k not in found and env.satisfies(cand, goal):
            found[k] = cand
    return [found[k] for k in sorted(found)]


def widen(
    env: Env,
    state0: State,
    task: Task,
    base: list[State],
    manipulated: Sequence[int],
    spec: GeneratorSpec,
    limit: int,
) -> list[State]:
    """``base`` (Alg. 1's G_tau, the plan's end first) followed by the extra candidates of
    ``spec`` (at most ``limit`` states in all; see the module docstring)."""
    if spec.name == ALG1 or spec.k == 0 or len(base) >= limit:
        return base
    room = limit - len(base)
    if spec.name == "followup":
        room = min(room, FOLLOWUP_CAP)
        if task.family == "clear":
            space = _product_space(_clear_slots(state0, task))
        else:
            space = _combined_space(_single_edits(state0, task, base[0]), spec.k)
    else:
        space = _wide_space(env, task, base, set(int(o) for o in manipulated), spec.k)
    key = f"{env.seed}|{state0}|{task}|{spec}".encode()
    return base + _collect(env, task, base, space, room, key)
