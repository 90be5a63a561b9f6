"""The knobs of the procedural restaurant generator, one frozen dataclass.

Two worlds (the ``world`` field), each with its own fields and defaults (:data:`WORLDS`):

* ``followup`` (the default): the follow-up's floor plans. Room areas are drawn from quantile
  functions fitted to the follow-up's stored layouts that its own generator accepts, the door
  is 2 m wide and centred on the shared wall, footprints keep the follow-up's gaps, and move
  costs are paths on a grid whose obstacles are not inflated (``path_inflation`` 0).
* ``antplan-v1``: antplan's first generator, kept unchanged: room sides drawn from ranges,
  paths on a grid inflated by the robot's radius.

Lengths are metres, areas square metres. A ``(low, high)`` field is an inclusive range a value
is drawn from uniformly (then snapped to the grid). A knot field (:data:`KNOT_FIELDS`) is a
quantile function: ``k >= 2`` non-decreasing knots at the probabilities ``0, 1/(k-1), ..., 1``,
linear in between (two knots: a uniform range). :meth:`RestaurantConfig.check` bounds every
field so that a world is generable in bounded memory and time (at most :data:`MAX_CELLS` grid
cells). A JSON config without a ``world`` field is ``antplan-v1`` when it names a field only
that world has (documents written before worlds existed list every field), else ``followup``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import Fields

MAX_CELLS = 1_000_000
"""Most occupancy grid cells a configuration may ask for (about 30 MB of graph)."""
MAX_KNOTS = 101
"""Most knots of a quantile function field."""

#: Inclusive bounds of every numeric field (every item of a range or knot field).
RANGES: dict[str, tuple[float, float]] = {
    "kitchen_width": (2.0, 50.0),
    "kitchen_height": (2.0, 50.0),
    "serving_width": (2.0, 50.0),
    "serving_height": (2.0, 50.0),
    "kitchen_area": (4.0, 2500.0),
    "serving_area": (4.0, 2500.0),
    "area_correlation": (-1.0, 1.0),
    "kitchen_aspect": (0.1, 10.0),
    "serving_aspect": (0.1, 10.0),
    "door_width": (0.4, 10.0),
    "door_clearance": (0.0, 5.0),
    "free_standing": (0.0, 1.0),
    "container_size": (0.1, 5.0),
    "wall_gap": (0.0, 2.0),
    "clearance": (0.0, 5.0),
    "robot_radius": (0.0, 1.0),
    "path_inflation": (0.0, 1.0),
    "resolution": (0.02, 0.5),
    "max_objects": (0, 12),
    "p_dirty": (0.0, 1.0),
    "p_machine_water": (0.0, 1.0),
    "cost_scale": (0.001, 1000.0),
}
KNOT_FIELDS = ("kitchen_area", "serving_area", "kitchen_aspect", "serving_aspect")

_COMMON: dict[str, Any] = {
    "container_size": (0.5, 1.0),
    "robot_radius": 0.2,
    "resolution": 0.1,
    "max_objects": 2,
    "p_dirty": 0.5,
    "p_machine_water": 0.5,
    "cost_scale": 1.0,
}
WORLDS: dict[str, dict[str, Any]] = {
    # Deciles of the room areas of the follow-up's 1,940 stored layouts
    # (environments/layouts/restaurant_samples.json), each weighted by how often the
    # follow-up's own generate_restaurant (environments/sampling.py) accepts it on a first
    # attempt (5 runs per layout); the copula's correlation 2 sin(pi rho_s / 6) of their
    # weighted Spearman rho_s = 0.252. docs/restaurant.md gives the command and the tables.
    "followup": {
        "kitchen_area": (16.5, 25.3, 27.3, 29.5, 32.1, 34.7, 37.3, 40.5, 44.3, 51.3, 72.3),
        "serving_area": (5.6, 12.5, 14.4, 17.5, 20.0, 22.8, 25.8, 28.5, 32.7, 38.1, 72.1),
        "area_correlation": 0.26,
        "kitchen_aspect": (1.0, 2.0),
        "serving_aspect": (1.0, 3.0),
        "door_width": (2.0, 2.0),
        "door_clearance": 1.2,
        "free_standing": 0.38,
        "wall_gap": 0.2,
        "clearance": 0.2,
        "path_inflation": 0.0,
        **_COMMON,
    },
    "antplan-v1": {
        "kitchen_width": (5.5, 6.5),
        "kitchen_height": (7.5, 8.5),
        "serving_width": (3.5, 4.5),
        "serving_height": (5.5, 7.5),
        "door_width": (1.2, 2.0),
        "wall_gap": 0.1,
        "clearance": 0.6,
        **_COMMON,
    },
}
"""Each world's fields and their defaults."""
DEFAULT_WORLD = "followup"
_V1_ONLY = sorted(set(WORLDS["antplan-v1"]) - set(WORLDS["followup"]))


@dataclass(frozen=True)
class RestaurantConfig:
    """Parameters of :func:`antplan.domains.restaurant.generate.generate`.

    A field left ``None`` takes its world's default (:data:`WORLDS`); a field the world does
    not have must stay ``None``.
    """

    world: str = DEFAULT_WORLD
    """Which generator and defaults: ``followup`` or ``antplan-v1`` (module doc)."""
    kitchen_width: tuple[float, float] | None = None
    """(antplan-v1) Range of the kitchen's width (x); the serving room adjoins its east wall."""
    kitchen_height: tuple[float, float] | None = None
    """(antplan-v1) Range of the kitchen's height (y): the plan is about this tall."""
    serving_width: tuple[float, float] | None = None
    """(antplan-v1) Range of the serving room's width (x)."""
    serving_height: tuple[float, float] | None = None
    """(antplan-v1) Range of the serving room's height (y), capped at the kitchen's."""
    kitchen_area: tuple[float, ...] | None = None
    """(followup) Knots of the kitchen's area (square metres)."""
    serving_area: tuple[float, ...] | None = None
    """(followup) Knots of the serving room's area (square metres)."""
    area_correlation: float | None = None
    """(followup) Correlation of the Gaussian copula joining the two areas' draws."""
    kitchen_aspect: tuple[float, ...] | None = None
    """(followup) Knots of the kitchen's extent along the shared wall (y) over its depth (x)."""
    serving_aspect: tuple[float, ...] | None = None
    """(followup) Knots of the same ratio for the serving room, whose extent along the wall
    is then capped at the kitchen's (its area kept)."""
    door_width: tuple[float, float] | None = None
    """Range of the width of the door on the shared wall."""
    door_clearance: float | None = None
    """(followup) Least distance from a footprint to the door's segment (the follow-up's
    1 m door buffer plus its 0.2 m container buffer)."""
    free_standing: float | None = None
    """(followup) Probability that a footprint stands free in its room rather than against a
    wall (the follow-up's maps: 979 of 2,600 footprints more than 0.25 m from every wall)."""
    container_size: tuple[float, float] | None = None
    """Range of each side of a container's rectangular footprint."""
    wall_gap: float | None = None
    """Gap between a footprint and the wall it stands against."""
    clearance: float | None = None
    """Least free distance between two footprints (antplan-v1: and around the door)."""
    robot_radius: float | None = None
    """The robot's radius: access points and the start stand at least this far from walls and
    footprints (antplan-v1: the grid's obstacles are also inflated by it)."""
    path_inflation: float | None = None
    """(followup) Obstacles of the move-cost grid are inflated by this much (0: the robot's
    path is a point's, as the follow-up's; at most ``robot_radius``)."""
    resolution: float | None = None
    """Side of an occupancy grid cell."""
    max_objects: int | None = None
    """Most objects a container gets in an initial state (the follow-up: 0-2)."""
    p_dirty: float | None = None
    """Probability that a washable object starts dirty."""
    p_machine_water: float | None = None
    """Probability that the coffee machine's tank starts with water."""
    cost_scale: float | None = None
    """Multiplier on move costs: a move costs round(path length / resolution * cost_scale)."""

    def __post_init__(self) -> None:
        if not isinstance(self.world, str) or self.world not in WORLDS:
            raise AntplanError(
                f"config field 'world': expected one of {', '.join(WORLDS)}, got {self.world!r}"
            )
        preset = WORLDS[self.world]
        for f in fields(self)[1:]:
            value = getattr(self, f.name)
            if isinstance(value, list):
                value = tuple(value)
            if f.name not in preset and value is not None:
                raise AntplanError(
                    f"config field '{f.name}': not a field of world '{self.world}' (its"
                    f" fields: {', '.join(self.field_names())})"
                )
            object.__setattr__(self, f.name, preset.get(f.name) if value is None else value)
        self.check()

    def field_names(self) -> list[str]:
        """The fields of this config's world, in declaration order (``world`` first)."""
        return [f.name for f in fields(self) if f.name == "world" or f.name in WORLDS[self.world]]

    def check(self) -> None:
        """Raise a one-line :class:`AntplanError` naming the first bad field."""
        preset = WORLDS[self.world]
        for name in self.field_names()[1:]:
            object.__setattr__(self, name, _typed(name, getattr(self, name), preset[name]))
            _check_range(name, getattr(self, name))
        res = self.resolution
        width, height = self.extent()
        cells = math.ceil(width / res) * math.ceil(height / res)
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
        if self.world == "antplan-v1" and self.door_width[1] > self.serving_height[0]:
            raise AntplanError(
                "config field 'door_width': the widest door must fit the shortest serving room"
                f" wall ({self.serving_height[0]:g} m)"
            )
        if self.world == "followup" and self.path_inflation > self.robot_radius:
            raise AntplanError(
                f"config field 'path_inflation': expected at most robot_radius"
                f" ({self.robot_radius:g} m), got {self.path_inflation:g}"
            )

    def door_margin(self) -> float:
        """Least wall between the door and either end of the shared wall."""
        return self.robot_radius + self.resolution

    def extent(self) -> tuple[float, float]:
        """An upper bound on the plan's width and height (metres)."""
        if self.world == "antplan-v1":
            return (self.kitchen_width[1] + self.serving_width[1], self.kitchen_height[1])
        area_k, area_s = self.kitchen_area[-1], self.serving_area[-1]
        low, high = self.kitchen_aspect[0], self.kitchen_aspect[-1]
        shortest = self.door_width[0] + 2 * self.door_margin()
        width = math.sqrt(area_k / low) + area_s / shortest + 2 * self.resolution
        return (width, math.sqrt(area_k * high) + self.resolution)

    def to_json(self) -> dict:
        return {
            name: list(v) if isinstance(v := getattr(self, name), tuple) else v
            for name in self.field_names()
        }

    @classmethod
    def from_json(cls, data: Any) -> RestaurantConfig:
        """Inverse of :meth:`to_json`; missing fields keep their world's defaults."""
        f = Fields(data, "config")
        world = f.get("world", str, None)
        if world is None:
            world = "antplan-v1" if any(k in f.data for k in _V1_ONLY) else DEFAULT_WORLD
        if world not in WORLDS:
            raise AntplanError(
                f"config field 'world': expected one of {', '.join(WORLDS)}, got {world!r}"
            )
        known = [x.name for x in fields(cls) if x.name == "world" or x.name in WORLDS[world]]
        unknown = sorted(set(f.data) - set(known))
        if unknown:
            raise AntplanError(
                f"config: unknown field '{unknown[0]}' for world '{world}' (known:"
                f" {', '.join(known)})"
            )
        values: dict[str, Any] = {"world": world}
        for name in known[1:]:
            if name in f.data:
                kind = list if isinstance(WORLDS[world][name], tuple) else (int, float)
                values[name] = f.get(name, kind)
        return cls(**values)


def _check_range(name: str, value: Any) -> None:
    low, high = RANGES[name]
    lo, hi = (str(v) if isinstance(v, int) else f"{v:g}" for v in (low, high))
    items = value if isinstance(value, tuple) else (value,)
    bad = any(not math.isfinite(v) or not low <= v <= high for v in items)
    if isinstance(value, tuple):
        decreasing = any(a > b for a, b in zip(value, value[1:], strict=False))
        if bad or decreasing:
            shape = (
                f"2 to {MAX_KNOTS} non-decreasing knots, each in [{lo}, {hi}]"
                if name in KNOT_FIELDS
                else f"[low, high] with {lo} <= low <= high <= {hi}"
            )
            raise AntplanError(f"config field '{name}': expected {shape}, got {list(value)}")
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
        sizes = range(2, MAX_KNOTS + 1) if name in KNOT_FIELDS else (2,)
        items = [number(v, 0.0) for v in value] if isinstance(value, tuple) else None
        if items is None or len(items) not in sizes or None in items:
            shape = f"2 to {MAX_KNOTS} numbers" if name in KNOT_FIELDS else "[low, high] numbers"
            raise AntplanError(f"config field '{name}': expected {shape}, got {value!r}")
        return tuple(items)
    v = number(value, default)
    if v is None:
        kind = "a number" if isinstance(default, float) else "an integer"
        raise AntplanError(f"config field '{name}': expected {kind}, got {value!r}")
    return v
