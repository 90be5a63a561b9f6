"""The knobs of the procedural restaurant generator, one frozen dataclass.

Lengths are metres. A ``(low, high)`` field is an inclusive range a value is drawn from
uniformly (then snapped to the grid). :meth:`RestaurantConfig.check` bounds every field so
that a world is generable in bounded memory and time (at most :data:`MAX_CELLS` grid cells).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import Fields

MAX_CELLS = 1_000_000
"""Most occupancy grid cells a configuration may ask for (about 30 MB of graph)."""

#: Inclusive bounds of every field (both ends of a range field).
RANGES: dict[str, tuple[float, float]] = {
    "kitchen_width": (2.0, 50.0),
    "kitchen_height": (2.0, 50.0),
    "serving_width": (2.0, 50.0),
    "serving_height": (2.0, 50.0),
    "door_width": (0.4, 10.0),
    "container_size": (0.1, 5.0),
    "wall_gap": (0.0, 2.0),
    "clearance": (0.0, 5.0),
    "robot_radius": (0.0, 1.0),
    "resolution": (0.02, 0.5),
    "max_objects": (0, 12),
    "p_dirty": (0.0, 1.0),
    "p_machine_water": (0.0, 1.0),
    "cost_scale": (0.001, 1000.0),
}


@dataclass(frozen=True)
class RestaurantConfig:
    """Parameters of :func:`antplan.domains.restaurant.generate.generate`."""

    kitchen_width: tuple[float, float] = (5.5, 6.5)
    """Range of the kitchen's width (x, metres); the serving room adjoins its east wall."""
    kitchen_height: tuple[float, float] = (7.5, 8.5)
    """Range of the kitchen's height (y, metres): the plan is about this tall."""
    serving_width: tuple[float, float] = (3.5, 4.5)
    """Range of the serving room's width (x, metres): kitchen + serving room is about 10 m."""
    serving_height: tuple[float, float] = (5.5, 7.5)
    """Range of the serving room's height (y, metres), capped at the kitchen's."""
    door_width: tuple[float, float] = (1.2, 2.0)
    """Range of the width of the door on the shared wall (metres)."""
    container_size: tuple[float, float] = (0.5, 1.0)
    """Range of each side of a container's rectangular footprint (metres)."""
    wall_gap: float = 0.1
    """Gap between a footprint and the wall it stands against (metres)."""
    clearance: float = 0.6
    """Least free distance between two footprints, and around the door (metres)."""
    robot_radius: float = 0.2
    """The robot's radius: grid cells closer than this to a wall or footprint are occupied."""
    resolution: float = 0.1
    """Side of an occupancy grid cell (metres)."""
    max_objects: int = 2
    """Most objects a container gets in an initial state (the follow-up: 0-2)."""
    p_dirty: float = 0.5
    """Probability that a washable object starts dirty."""
    p_machine_water: float = 0.5
    """Probability that the coffee machine's tank starts with water."""
    cost_scale: float = 1.0
    """Multiplier on move costs: a move costs round(path length / resolution * cost_scale)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, list):
                object.__setattr__(self, f.name, tuple(value))
        self.check()

    def check(self) -> None:
        """Raise a one-line :class:`AntplanError` naming the first bad field."""
        for f in fields(self):
            object.__setattr__(self, f.name, _typed(f.name, getattr(self, f.name), f.default))
            _check_range(f.name, getattr(self, f.name))
        res = self.resolution
        width = self.kitchen_width[1] + self.serving_width[1]
        cells = math.ceil(width / res) * math.ceil(self.kitchen_height[1] / res)
        if cells > MAX_CELLS:
            raise AntplanError(
                f"config field 'resolution': {res:g} m gives {cells:,} grid cells for rooms this"
                f" large; at most {MAX_CELLS:,}"
            )
        if self.robot_radius < res:
            raise AntplanError(
                f"config field 'robot_radius': expected at least the resolution ({res:g} m),"
                f" got {self.robot_radius:g} (walls would be thinner than a cell)"
            )
        if self.door_width[1] > self.serving_height[0]:
            raise AntplanError(
                "config field 'door_width': the widest door must fit the shortest serving room"
                f" wall ({self.serving_height[0]:g} m)"
            )

    def to_json(self) -> dict:
        return {
            f.name: list(getattr(self, f.name))
            if isinstance(getattr(self, f.name), tuple)
            else getattr(self, f.name)
            for f in fields(self)
        }

    @classmethod
    def from_json(cls, data: Any) -> RestaurantConfig:
        """Inverse of :meth:`to_json`; missing fields keep their defaults."""
        f = Fields(data, "config")
        known = [x.name for x in fields(cls)]
        unknown = sorted(set(f.data) - set(known))
        if unknown:
            raise AntplanError(f"config: unknown field '{unknown[0]}' (known: {', '.join(known)})")
        values = {}
        for x in fields(cls):
            kind = list if isinstance(x.default, tuple) else (int, float)
            if x.name in f.data:
                values[x.name] = f.get(x.name, kind)
        return cls(**values)


def _check_range(name: str, value: Any) -> None:
    low, high = RANGES[name]
    lo, hi = (str(v) if isinstance(v, int) else f"{v:g}" for v in (low, high))
    items = value if isinstance(value, tuple) else (value,)
    bad = any(not math.isfinite(v) or not low <= v <= high for v in items)
    if isinstance(value, tuple):
        if bad or value[0] > value[1]:
            raise AntplanError(
                f"config field '{name}': expected [low, high] with {lo} <= low <= high <= {hi},"
                f" got {list(value)}"
            )
    elif bad:
        raise AntplanError(f"config field '{name}': expected a value in [{lo}, {hi}], got {value}")


def _typed(name: str, value: Any, default: Any) -> Any:
    """``value`` checked against the type of the field's default (ints widen to floats)."""

    def number(v: Any, like: Any) -> Any:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return None
        if isinstance(like, float):
            return float(v)
        return v if isinstance(v, int) else None

    if isinstance(default, tuple):
        items = (
            [number(v, d) for v, d in zip(value, default, strict=False)]
            if isinstance(value, tuple)
            else None
        )
        if items is None or len(value) != 2 or None in items:
            raise AntplanError(
                f"config field '{name}': expected [low, high] numbers, got {value!r}"
            )
        return tuple(items)
    v = number(value, default)
    if v is None:
        kind = "a number" if isinstance(default, float) else "an integer"
        raise AntplanError(f"config field '{name}': expected {kind}, got {value!r}")
    return v
