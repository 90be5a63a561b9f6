"""A restaurant state: where every object is, what the robot holds, what is dirty or filled.

Persistent facts (carried from task to task): object places, the held object, the robot's
place, dirt, water in fillables and in the coffee machine. Transient facts are products a task
serves and a customer consumes: coffee in a cup or mug, spread on the bread, the apple in the
bowl. :func:`settle` removes them (and the water of cups and mugs standing on a serving table)
when a task ends, as the follow-up's ``get_final_state_from_plan`` does.
"""

from __future__ import annotations

from dataclasses import dataclass

from antplan.domains.restaurant import model as m


@dataclass(frozen=True, slots=True)
class State:
    """One restaurant state (hashable, compared by value).

    ``where[o]`` is the container index of object ``o`` (``-1`` while it is held), ``robot``
    a place index (``model.START`` = the start pose), ``held`` the held object or ``-1``;
    ``dirty``, ``water`` and ``coffee`` are bit masks over object indices.
    """

    where: tuple[int, ...]
    robot: int = m.START
    held: int = -1
    dirty: int = 0
    water: int = 0
    coffee: int = 0
    machine_water: bool = False
    sandwich: bool = False
    """Orange spread applied on the bread (transient)."""
    fruit: bool = False
    """The apple sliced into the bowl (transient)."""

    def plainly_valid(self) -> bool:
        """True only for a valid state of plain ints and bools (``problems()`` empty): the
        quick test of hot paths; False means "look closer", not "invalid"."""
        w, held = self.where, self.held
        if type(w) is not tuple or len(w) != m.N_OBJECTS or set(map(type, w)) != {int}:
            return False
        ints = (self.robot, held, self.dirty, self.water, self.coffee)
        flags = (self.machine_water, self.sandwich, self.fruit)
        if set(map(type, ints)) != {int} or set(map(type, flags)) != {bool}:
            return False
        if min(w) < -1 or max(w) >= m.N_CONTAINERS or not 0 <= self.robot < m.N_PLACES:
            return False
        if w.count(-1) != (held >= 0) or (held >= 0 and (held >= m.N_OBJECTS or w[held] != -1)):
            return False
        masks = ((self.dirty, m.WASHABLE), (self.water, m.FILLABLE), (self.coffee, m.DRINKWARE))
        return all(x >= 0 and not x & ~a for x, a in masks) and not self.water & self.coffee

    def problems(self) -> list[str]:
        """What makes this state invalid (empty list: valid); messages name the field."""
        out = []
        if len(self.where) != m.N_OBJECTS:
            return [f"where: expected {m.N_OBJECTS} entries, got {len(self.where)}"]
        for o, c in enumerate(self.where):
            if not -1 <= c < m.N_CONTAINERS:
                out.append(f"where.{m.OBJECTS[o]}: expected a container index, got {c}")
        held = [o for o, c in enumerate(self.where) if c == -1]
        if held != ([self.held] if self.held >= 0 else []):
            out.append(f"held: {self.held} does not match the objects with no place {held}")
        if not 0 <= self.robot < m.N_PLACES:
            out.append(f"robot: expected a place index 0-{m.N_PLACES - 1}, got {self.robot}")
        full = (1 << m.N_OBJECTS) - 1
        for name, mask, allowed in (
            ("dirty", self.dirty, m.WASHABLE),
            ("water", self.water, m.FILLABLE),
            ("coffee", self.coffee, m.DRINKWARE),
        ):
            if not 0 <= mask <= full or mask & ~allowed:
                out.append(f"{name}: mask {mask} sets objects that cannot be {name}")
        if self.water & self.coffee:
            out.append("water/coffee: an object holds both")
        return out


def settle(state: State) -> State:
    """The state the next task starts from: served products consumed (see the module doc)."""
    on_table = sum(1 << o for o, c in enumerate(state.where) if c in m.TABLES)
    water = state.water & ~(on_table & m.DRINKWARE)
    if (water, state.coffee, state.sandwich, state.fruit) == (state.water, 0, False, False):
        return state
    return State(
        state.where,
        state.robot,
        state.held,
        state.dirty,
        water,
        0,
        state.machine_water,
        False,
        False,
    )
