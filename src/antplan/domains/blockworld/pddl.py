"""PDDL for the blockworld: the shipped domain file and a problem writer.

Goals are plain conjunctions: ``(in-region X R)`` for a task directive (a fluent that ``place``
sets and ``pick`` clears, with the static ``loc-in-region``), ``(at X L)`` for an exact goal
state. Existential goals would become axioms, which ``astar(lmcut())`` rejects. The type of
places (locations and the robot's start) is ``spot``: ``place`` is an action's name, and a name
used as both is refused by some tools (unified-planning's PDDL reader among them).
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from antplan.core.types import Goal
from antplan.domains.blockworld.world import Env, State

_PICK_PLACE = "(increase (total-cost) 100)"


@cache
def domain_text(pick_place_cost: int = 100) -> str:
    """The text of ``domain.pddl`` shipped in the package, with the given pick/place cost."""
    text = resources.files("antplan.domains.blockworld").joinpath("domain.pddl").read_text()
    return text.replace(_PICK_PLACE, f"(increase (total-cost) {int(pick_place_cost)})")


def goal_atoms_pddl(env: Env, goal: Goal) -> list[str]:
    """The goal's atoms as PDDL, in order, with the environment's spelling (checked)."""
    return ["(" + " ".join(atom) + ")" for atom in env.goal_spec(goal).atoms]


def problem_text(env: Env, state: State, goal: Goal, name: str = "task") -> str:
    """The PDDL problem for reaching ``goal`` from ``state`` in ``env``."""
    env.check_state(state)
    places = env.place_names
    locs = places[:-1]
    lines = [f"(define (problem {name})", "  (:domain antplan-blockworld)", "  (:objects"]
    lines.append("    " + " ".join(locs) + " - location")
    lines.append(f"    {places[-1]} - spot")
    lines.append("    " + " ".join(b.name for b in env.blocks) + " - block")
    lines.append("    " + " ".join(r.name for r in env.regions) + " - region)")
    init = [f"(robot-at {places[state.robot]})"]
    init.append("(hand-empty)" if state.held < 0 else f"(holding {env.blocks[state.held].name})")
    occupied = set()
    for b, loc in zip(env.blocks, state.blocks, strict=True):
        if loc >= 0:
            occupied.add(loc)
            region = env.regions[env.locations[loc].region].name
            init.append(f"(at {b.name} {locs[loc]})")
            init.append(f"(in-region {b.name} {region})")
    init += [f"(free {locs[i]})" for i in range(len(locs)) if i not in occupied]
    init += [f"(loc-in-region {loc.name} {env.regions[loc.region].name})" for loc in env.locations]
    init.append("(= (total-cost) 0)")
    n = len(places)
    for i in range(n):
        for j in range(n):
            init.append(f"(= (move-cost {places[i]} {places[j]}) {int(env.move_cost[i, j])})")
    lines.append("  (:init")
    lines += ["    " + a for a in init]
    lines.append("  )")
    lines.append("  (:goal (and " + " ".join(goal_atoms_pddl(env, goal)) + "))")
    lines.append("  (:metric minimize (total-cost)))")
    return "\n".join(lines) + "\n"
