"""PDDL for the restaurant: a STRIPS domain with action costs, and a problem writer.

The domain has no quantifiers, negative preconditions, disjunctions or conditional effects,
so Fast Downward's ``astar(lmcut())`` and ``astar(hmax())`` take it. Every negated test of the
model is a positive complement that the effects keep in step with its fluent:

=================  =========================================================
fluent             complement
=================  =========================================================
``(dirty o)``      ``(clean o)`` (objects that cannot get dirty are clean)
water, coffee      ``(empty o)``: neither ``(has-water o)`` nor ``(has-coffee o)``
machine water      ``(machine-water)`` / ``(machine-dry)``
sandwich           ``(spread-applied bread)`` / ``(no-spread)``
``(at o c)``       ``(not-at o c)`` for every object and container (true while held)
=================  =========================================================

so the goal ``("clear", C)`` becomes the conjunction of ``(not-at O C)`` over all objects.
The four containers and the object that actions name without a parameter (``("fill", O)``
needs the robot at the fountain) are domain constants. Static attributes are predicates.
Places are of type ``spot`` (the start pose) or ``container - spot``; a move goes along a
``(route from to)`` (distinct places, target a container) and costs ``(move-cost from to)``.
Ground actions print exactly as the environment's :data:`~antplan.core.types.Action` tuples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

if TYPE_CHECKING:
    from antplan.domains.restaurant.world import Env

CONSTANT_PLACES = ("fountain", "coffeemachine", "countertop", "dishwasher")
CONSTANT_OBJECTS = ("coffeegrinds",)

# Static object attributes of the domain: predicate -> objects (from the model's masks).
STATIC_ATTRIBUTES: tuple[tuple[str, int], ...] = (
    ("fillable", m.FILLABLE),
    ("washable", m.WASHABLE),
    ("jar", m.JARS),
    ("drinkware", m.DRINKWARE),
    ("spreadable", 1 << m.BREAD),
    ("spread", 1 << m.SPREAD),
    ("cutting-tool", 1 << m.KNIFE),
    ("slicable", 1 << m.APPLE),
    ("fruit-bowl", 1 << m.BOWL),
)

_STATIC_PREDICATES = "\n".join(f"    ({name} ?o - item)" for name, _ in STATIC_ATTRIBUTES)

_DOMAIN = f"""\
; antplan restaurant: one robot with one hand carries objects between containers, fills cups,
; mugs and jars with water, makes coffee, washes dishes and makes sandwiches and fruit bowls.
; Move costs are grid distances between access points; other costs as the authors' follow-up.
; Negations are compiled into positive complements kept by the effects (see pddl.py).
(define (domain antplan-restaurant)
  (:requirements :strips :typing :action-costs)
  (:types spot item - object
          container - spot)
  (:constants {" ".join(CONSTANT_PLACES)} - container
              {" ".join(CONSTANT_OBJECTS)} - item)
  (:predicates
    (robot-at ?p - spot)
    (route ?from - spot ?to - container)
    (hand-free)
    (holding ?o - item)
    (at ?o - item ?c - container)
    (not-at ?o - item ?c - container)
    (clean ?o - item)
    (dirty ?o - item)
    (empty ?o - item)
    (has-water ?o - item)
    (has-coffee ?o - item)
    (machine-water)
    (machine-dry)
    (no-spread)
    (spread-applied ?b - item)
    (in-bowl ?a - item ?b - item)
{_STATIC_PREDICATES}
  )
  (:functions
    (move-cost ?from - spot ?to - container) - number
    (total-cost) - number)
  (:action move
    :parameters (?from - spot ?to - container)
    :precondition (and (robot-at ?from) (route ?from ?to))
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (move-cost ?from ?to))))
  (:action pick
    :parameters (?o - item ?c - container)
    :precondition (and (hand-free) (robot-at ?c) (at ?o ?c))
    :effect (and (holding ?o) (not (hand-free)) (not (at ?o ?c)) (not-at ?o ?c)
                 (increase (total-cost) {m.PICK})))
  (:action place
    :parameters (?o - item ?c - container)
    :precondition (and (holding ?o) (robot-at ?c))
    :effect (and (at ?o ?c) (not (not-at ?o ?c)) (hand-free) (not (holding ?o))
                 (increase (total-cost) {m.PLACE})))
  (:action fill
    :parameters (?o - item)
    :precondition (and (holding ?o) (fillable ?o) (robot-at fountain) (clean ?o) (empty ?o))
    :effect (and (has-water ?o) (not (empty ?o)) (increase (total-cost) {m.FILL})))
  (:action refill
    :parameters (?o - item ?j - item ?c - container)
    :precondition (and (holding ?o) (fillable ?o) (clean ?o) (empty ?o)
                       (jar ?j) (at ?j ?c) (robot-at ?c) (has-water ?j))
    :effect (and (has-water ?o) (not (empty ?o)) (increase (total-cost) {m.REFILL})))
  (:action pour
    :parameters (?o - item)
    :precondition (and (holding ?o) (has-water ?o) (robot-at coffeemachine))
    :effect (and (not (has-water ?o)) (empty ?o) (machine-water) (not (machine-dry))
                 (increase (total-cost) {m.POUR})))
  (:action drain
    :parameters (?o - item)
    :precondition (and (holding ?o) (has-water ?o) (robot-at fountain))
    :effect (and (not (has-water ?o)) (empty ?o) (increase (total-cost) {m.DRAIN})))
  (:action make-coffee
    :parameters (?o - item)
    :precondition (and (drinkware ?o) (at ?o coffeemachine) (robot-at coffeemachine)
                       (machine-water) (at coffeegrinds coffeemachine) (clean ?o) (empty ?o))
    :effect (and (has-coffee ?o) (not (empty ?o)) (dirty ?o) (not (clean ?o))
                 (machine-dry) (not (machine-water)) (increase (total-cost) {m.MAKE_COFFEE})))
  (:action wash
    :parameters (?o - item)
    :precondition (and (dirty ?o) (at ?o dishwasher) (robot-at dishwasher))
    :effect (and (not (dirty ?o)) (clean ?o) (increase (total-cost) {m.WASH})))
  (:action apply-spread
    :parameters (?b - item ?s - item ?k - item)
    :precondition (and (spreadable ?b) (spread ?s) (cutting-tool ?k) (robot-at countertop)
                       (at ?b countertop) (at ?s countertop) (holding ?k) (clean ?k)
                       (no-spread))
    :effect (and (spread-applied ?b) (not (no-spread)) (dirty ?k) (not (clean ?k))
                 (increase (total-cost) {m.APPLY_SPREAD})))
  (:action make-fruit-bowl
    :parameters (?a - item ?w - item ?k - item)
    :precondition (and (slicable ?a) (fruit-bowl ?w) (cutting-tool ?k) (robot-at countertop)
                       (at ?a countertop) (at ?w countertop) (holding ?k) (clean ?k)
                       (clean ?w))
    :effect (and (in-bowl ?a ?w) (dirty ?k) (not (clean ?k)) (dirty ?w) (not (clean ?w))
                 (increase (total-cost) {m.MAKE_FRUIT_BOWL}))))
"""

# Goal predicate -> the kinds of its arguments ("o" object, "c" container).
_GOAL_ARGS: dict[str, str] = {
    "hand-free": "",
    "at": "oc",
    "has-water": "o",
    "has-coffee": "o",
    "empty": "o",
    "clean": "o",
    "dirty": "o",
    "spread-applied": "o",
    "in-bowl": "oo",
    "clear": "c",
    "machine-water": "",
    "machine-dry": "",
}


def domain_text() -> str:
    """The PDDL domain ``antplan-restaurant`` (the same text every call)."""
    return _DOMAIN


def goal_atoms_pddl(goal: Goal) -> list[str]:
    """The goal's atoms as PDDL, one to one except ``("clear", C)``: ``(not-at O C)`` for all O."""
    out: list[str] = []
    for atom in goal.atoms:
        head, args = atom[0], atom[1:]
        kinds = _GOAL_ARGS.get(head)
        if kinds is None:
            raise AntplanError(f"goal atom {atom!r}: unknown predicate '{head}'")
        names = {"o": m.OBJECT_INDEX, "c": m.CONTAINER_INDEX}
        if len(args) != len(kinds) or any(
            a not in names[k] for a, k in zip(args, kinds, strict=False)
        ):
            what = ", ".join({"o": "object", "c": "container"}[k] for k in kinds) or "nothing"
            raise AntplanError(f"goal atom {atom!r}: expected arguments ({what})")
        if head == "clear":
            out += [f"(not-at {o} {args[0]})" for o in m.OBJECTS]
        else:
            out.append("(" + " ".join(atom) + ")")
    return list(dict.fromkeys(out))


def _check_costs(move_cost: np.ndarray) -> np.ndarray:
    cost = np.asarray(move_cost)
    if cost.shape != (m.N_PLACES, m.N_PLACES) or not np.issubdtype(cost.dtype, np.integer):
        raise AntplanError(
            f"move_cost: expected an integer ({m.N_PLACES}, {m.N_PLACES}) matrix,"
            f" got {cost.dtype} {cost.shape}"
        )
    off = ~np.eye(m.N_PLACES, dtype=bool)
    if (cost[off] <= 0).any():
        raise AntplanError("move_cost: expected positive costs between distinct places")
    return cost


def init_atoms(state: State) -> list[str]:
    """The state's fluents and their complements, as PDDL atoms (the problem's dynamic init)."""
    problems = state.problems()
    if problems:
        raise AntplanError(f"state: {problems[0]}")
    init = [f"(robot-at {m.PLACES[state.robot]})"]
    init.append("(hand-free)" if state.held < 0 else f"(holding {m.OBJECTS[state.held]})")
    for o, name in enumerate(m.OBJECTS):
        for c, cname in enumerate(m.CONTAINERS):
            init.append(f"({'at' if state.where[o] == c else 'not-at'} {name} {cname})")
    for o, name in enumerate(m.OBJECTS):
        init.append(f"({'dirty' if state.dirty >> o & 1 else 'clean'} {name})")
        if state.water >> o & 1:
            init.append(f"(has-water {name})")
        elif state.coffee >> o & 1:
            init.append(f"(has-coffee {name})")
        else:
            init.append(f"(empty {name})")
    init.append("(machine-water)" if state.machine_water else "(machine-dry)")
    init.append(f"(spread-applied {m.OBJECTS[m.BREAD]})" if state.sandwich else "(no-spread)")
    if state.fruit:
        init.append(f"(in-bowl {m.OBJECTS[m.APPLE]} {m.OBJECTS[m.BOWL]})")
    return init


def _static_atoms(cost: np.ndarray) -> list[str]:
    out = [f"({p} {o})" for p, mask in STATIC_ATTRIBUTES for o in _names(mask)]
    for a, pa in enumerate(m.PLACES):
        for c, pc in enumerate(m.CONTAINERS):
            if a != c:
                out.append(f"(route {pa} {pc})")
            # The diagonal (0, no route) too: unified-planning validates only defined functions.
            out.append(f"(= (move-cost {pa} {pc}) {int(cost[a, c])})")
    return out


def _names(mask: int) -> list[str]:
    return [m.OBJECTS[o] for o in m.bits(mask)]


def problem_from(move_cost: np.ndarray, state: State, goal: Goal, name: str = "task") -> str:
    """The PDDL problem for reaching ``goal`` from ``state`` with move costs ``(14, 14)``."""
    cost = _check_costs(move_cost)
    goal_atoms = goal_atoms_pddl(goal)
    containers = [c for c in m.CONTAINERS if c not in CONSTANT_PLACES]
    items = [o for o in m.OBJECTS if o not in CONSTANT_OBJECTS]
    lines = [f"(define (problem {name})", "  (:domain antplan-restaurant)", "  (:objects"]
    lines.append("    " + " ".join(containers) + " - container")
    lines.append(f"    {m.START_NAME} - spot")
    lines.append("    " + " ".join(items) + " - item)")
    lines.append("  (:init")
    lines += ["    " + a for a in init_atoms(state) + _static_atoms(cost)]
    lines.append("    (= (total-cost) 0))")
    lines.append("  (:goal (and " + " ".join(goal_atoms) + "))")
    lines.append("  (:metric minimize (total-cost)))")
    return "\n".join(lines) + "\n"


def problem_text(env: Env, state: State, goal: Goal, name: str = "task") -> str:
    """:func:`problem_from` with the environment's ``move_cost`` (state and goal checked)."""
    env.check_state(state)
    env.check_goal(goal)
    return problem_from(env.move_cost, state, goal, name)
