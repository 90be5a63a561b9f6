"""Goal atoms resolved to masks, and the alternate goal states of a task (paper Alg. 1).

G_tau (``SetOfAlternateGoalStates``) as in the blockworld: the myopic plan pi's own end state
first, then every state that differs from it only in where the objects pi manipulated (picked
at least once) sit, each onto any container, kept if the task's goal still holds. The other
facts (dirt, water, coffee, the tank, the transients) stay as pi left them. Each object's
allowed containers are narrowed first (its ``at`` atom; no container the goal wants clear), so
the enumeration wastes no draws; every candidate is still checked with ``Env.satisfies``.

Robot. A candidate's robot stands at the candidate container of the object pi placed last
(for pi's own end state: where pi placed it), as the blockworld does.

Cap. Placements are enumerated in a fixed order (itertools.product over the objects in
manipulation order, containers ascending); beyond the caller's ``limit`` states the list is
pi's end plus ``limit - 1`` distinct placements drawn by a generator seeded from the env seed,
the start state and the task (same inputs, same list).
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Action, Goal
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

if TYPE_CHECKING:
    from antplan.domains.restaurant.tasks import Task
    from antplan.domains.restaurant.world import Env, GoalSpec

_USAGE = (
    "(hand-free), (at O C), (has-water O), (has-coffee O), (empty O), (clean O), (dirty O),"
    " (spread-applied bread), (in-bowl apple bowl1), (clear C), (machine-water), (machine-dry)"
)
_MASKS = ("has-water", "has-coffee", "empty", "clean", "dirty")


def parse_goal(goal: Goal) -> GoalSpec:
    """``goal``'s atoms as a :class:`~antplan.domains.restaurant.world.GoalSpec`; unknown
    predicates or names raise :class:`AntplanError`, a contradiction fills ``conflict``."""
    from antplan.domains.restaurant.world import GoalSpec, container, obj

    masks = dict.fromkeys(_MASKS, 0)
    at: dict[int, int] = {}
    flags = {"hand-free": False, "spread-applied": False, "in-bowl": False}
    clear, machine, conflict = 0, set(), ""
    for atom in goal.atoms:
        pred, args = atom[0].lower(), atom[1:]
        if pred == "at" and len(args) == 2:
            o, c = obj(args[0]), container(args[1])
            if at.setdefault(o, c) != c:
                conflict = conflict or f"goal puts {m.OBJECTS[o]} at two containers"
        elif pred in _MASKS and len(args) == 1:
            masks[pred] |= 1 << obj(args[0])
        elif pred == "clear" and len(args) == 1:
            clear |= 1 << container(args[0])
        elif pred in ("machine-water", "machine-dry") and not args:
            machine.add(pred == "machine-water")
        elif (pred, tuple(a.lower() for a in args)) in _FLAG_ATOMS:
            flags[pred] = True
        else:
            raise AntplanError(
                f"goal atom {atom} is not a restaurant goal atom (expected {_USAGE})"
            )
    conflict = conflict or _conflict(masks, at, clear, machine)
    return GoalSpec(
        hand_free=flags["hand-free"],
        at=tuple(sorted(at.items())),
        water=masks["has-water"],
        coffee=masks["has-coffee"],
        empty=masks["empty"],
        clean=masks["clean"],
        dirty=masks["dirty"],
        sandwich=flags["spread-applied"],
        fruit=flags["in-bowl"],
        clear=clear,
        machine=next(iter(machine)) if len(machine) == 1 else None,
        conflict=conflict,
    )


_FLAG_ATOMS = {
    ("hand-free", ()),
    ("spread-applied", ("bread",)),
    ("in-bowl", ("apple", "bowl1")),
}


def _names(mask: int) -> str:
    return ", ".join(m.OBJECTS[o] for o in m.bits(mask))


def _conflict(masks: dict[str, int], at: dict[int, int], clear: int, machine: set) -> str:
    """Why no state meets these atoms (``""``: some state does)."""
    water, coffee, empty = masks["has-water"], masks["has-coffee"], masks["empty"]
    checks = (
        (water & ~m.FILLABLE, "cannot hold water"),
        (coffee & ~m.DRINKWARE, "cannot hold coffee"),
        (masks["dirty"] & ~m.WASHABLE, "cannot be dirty"),
        (water & coffee, "cannot hold water and coffee"),
        ((water | coffee) & empty, "cannot be empty and full"),
        (masks["clean"] & masks["dirty"], "cannot be clean and dirty"),
    )
    for bad, why in checks:
        if bad:
            return f"goal: {_names(bad)} {why}"
    for o, c in at.items():
        if clear >> c & 1:
            return f"goal puts {m.OBJECTS[o]} at {m.CONTAINERS[c]} and wants it clear"
    if len(machine) > 1:
        return "goal wants the coffeemachine both with water and dry"
    return ""


def manipulated_objects(plan: Sequence[Action]) -> list[int]:
    """Indices of the objects ``plan`` picks, ordered by their last ``place``."""
    from antplan.domains.restaurant.world import obj

    order: list[int] = []
    for action in plan:
        verb = str(action[0]).lower()
        if verb in ("pick", "place"):
            o = obj(action[1])
            if verb == "place" and o in order:
                order.remove(o)
            if o not in order:
                order.append(o)
    return order


def _allowed(env: Env, task: Task, moving: Sequence[int]) -> list[list[int]]:
    """For each moving object, the containers its goal atoms leave it."""
    spec = env.goal_spec(task.goal(), check=False)
    pinned = dict(spec.at)
    open_ = [c for c in range(m.N_CONTAINERS) if not spec.clear >> c & 1]
    return [[pinned[o]] if o in pinned else open_ for o in moving]


def _sample(
    allowed: list[list[int]], count: int, rng: np.random.Generator, exclude: tuple[int, ...]
) -> list[tuple[int, ...]]:
    """Up to ``count`` distinct random placements other than ``exclude`` (sorted)."""
    found: set[tuple[int, ...]] = set()
    for _ in range(50 * count):
        if len(found) >= count:
            break
        pick = tuple(a[int(rng.integers(len(a)))] for a in allowed)
        if pick != exclude:
            found.add(pick)
    return sorted(found)


def alternate_goal_states(
    env: Env, state0: State, task: Task, plan: Sequence[Action], end: State, limit: int
) -> list[State]:
    """G_tau of Alg. 1: ``end`` first, then at most ``limit - 1`` other states that satisfy
    ``task`` and differ from ``end`` only in where the objects ``plan`` picked sit."""
    moving = [o for o in manipulated_objects(plan) if end.where[o] >= 0]
    if not moving or limit <= 1:
        return [end]
    allowed = _allowed(env, task, moving)
    mine = tuple(end.where[o] for o in moving)
    placements: list[tuple[int, ...]] = []
    capped = False
    for p in itertools.product(*allowed):
        if p == mine:
            continue
        if len(placements) >= limit - 1:
            capped = True
            break
        placements.append(p)
    if capped:
        key = f"{env.seed}|{state0}|{task}".encode()
        rng = np.random.default_rng(zlib.crc32(key))
        placements = _sample(allowed, limit - 1, rng, mine)
    goal = task.goal()
    out = [end]
    for p in placements:
        where = list(end.where)
        for o, c in zip(moving, p, strict=True):
            where[o] = c
        cand = State(tuple(where), p[-1], *_rest(end))
        if env.satisfies(cand, goal):
            out.append(cand)
    return out


def _rest(s: State) -> tuple:
    return (s.held, s.dirty, s.water, s.coffee, s.machine_water, s.sandwich, s.fruit)
