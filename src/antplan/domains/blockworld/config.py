"""The knobs of the procedural blockworld generator, one dataclass (see docs/environment.md)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from antplan.core.errors import AntplanError

#: Region colours besides red and blue, from which the remaining coloured regions are drawn.
EXTRA_COLOURS = ("green", "yellow", "purple", "orange")

#: RGBA of every colour a region or block can have (the GNN's colour feature).
RGBA = {
    "red": (1.0, 0.0, 0.0, 1.0),
    "blue": (0.0, 0.0, 1.0, 1.0),
    "green": (0.0, 0.6, 0.0, 1.0),
    "yellow": (1.0, 0.85, 0.0, 1.0),
    "purple": (0.5, 0.0, 0.5, 1.0),
    "orange": (1.0, 0.5, 0.0, 1.0),
    "white": (1.0, 1.0, 1.0, 1.0),
}


#: Inclusive range of every field (both ends of a ``[low, high]`` field). The bounds keep a
#: world generable in bounded memory and time: at most 6 x 10 = 60 locations (the native
#: planner's location sets are 64-bit masks), roadmaps of at most 5,000 samples x 50
#: neighbours checked against at most 20 obstacles, and move costs far below 2^40.
RANGES: dict[str, tuple[float, float]] = {
    "size": (50.0, 100_000.0),
    "extra_regions": (0, len(EXTRA_COLOURS)),
    "locations_per_region": (1, 10),
    "white_locations": (1, 10),
    "free_locations": (1, 60),
    "white_blocks": (0, 60),
    "obstacles": (0, 20),
    "obstacle_side": (1.0, 100_000.0),
    "slot_spacing": (1.0, 10_000.0),
    "robot_radius": (0.0, 10_000.0),
    "cost_scale": (0.001, 1000.0),
    "pick_place_cost": (0, 1_000_000),
    "tasks": (1, 1000),
    "two_directive_fraction": (0.0, 1.0),
    "colour_match": (0.0, 1.0),
    "roadmap_samples": (0, 5000),
    "roadmap_neighbours": (1, 50),
}


@dataclass(frozen=True)
class WorldConfig:
    """Parameters of :func:`antplan.domains.blockworld.generate`; ranges are inclusive."""

    size: float = 400.0
    """Side of the square world, in world units (the authors' early code used 400 x 400)."""
    extra_regions: tuple[int, int] = (1, 3)
    """How many coloured regions besides red and blue (drawn from green/yellow/purple/orange)."""
    locations_per_region: tuple[int, int] = (2, 2)
    """Locations (slots) in each coloured region: tight, because capacity is the lever."""
    white_locations: tuple[int, int] = (3, 3)
    """Locations in the single white region (where clutter may be put away)."""
    free_locations: tuple[int, int] = (2, 3)
    """Locations left empty; blocks = locations - free locations."""
    white_blocks: tuple[int, int] = (1, 3)
    """How many of the blocks are white clutter (never named in a task)."""
    obstacles: tuple[int, int] = (0, 3)
    """Rectangular obstacles between the regions."""
    obstacle_side: tuple[float, float] = (40.0, 110.0)
    """Side lengths of an obstacle, world units."""
    slot_spacing: float = 30.0
    """Distance between neighbouring locations inside a region."""
    robot_radius: float = 8.0
    """Obstacles are inflated by this much for the motion planner."""
    cost_scale: float = 1.0
    """Move cost per world unit of roadmap path length (rounded to an integer)."""
    pick_place_cost: int = 100
    """Cost of one pick and of one place (the paper: 100)."""
    tasks: tuple[int, int] = (20, 25)
    """Size of each environment's task distribution (the paper: 20-25)."""
    two_directive_fraction: float = 0.5
    """Probability that a task has two directives rather than one."""
    colour_match: float = 0.5
    """Probability that a directive sends a block to the region of its own colour."""
    roadmap_samples: int = 500
    """Random configurations of the probabilistic roadmap."""
    roadmap_neighbours: int = 12
    """Nearest neighbours each roadmap node tries to connect to."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, list):
                object.__setattr__(self, f.name, value := tuple(value))
            value = _typed(f.name, value, f.default)
            object.__setattr__(self, f.name, value)
            _check_range(f.name, value)
        if self.free_locations[0] < 1:
            raise AntplanError("config field 'free_locations': at least one location must be free")

    def to_json(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, data: dict) -> WorldConfig:
        if not isinstance(data, dict):
            raise AntplanError("config: expected a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise AntplanError(
                f"config: unknown field '{unknown[0]}' (known: {', '.join(sorted(known))})"
            )
        try:
            return cls(**data)
        except TypeError as exc:
            raise AntplanError(f"config: {exc}") from None


def _check_range(name: str, value) -> None:
    """``value`` (a number or ``[low, high]``, already typed) within :data:`RANGES`."""
    lo, hi = (str(x) if isinstance(x, int) else f"{x:g}" for x in RANGES[name])
    items = value if isinstance(value, tuple) else (value,)
    low, high = RANGES[name]
    bad = any(not (isinstance(v, int) or math.isfinite(v)) or not low <= v <= high for v in items)
    if isinstance(value, tuple):
        if bad or value[0] > value[1]:
            raise AntplanError(
                f"config field '{name}': expected [low, high] with {lo} <= low <= high <= {hi},"
                f" got {list(value)}"
            )
    elif bad:
        raise AntplanError(
            f"config field '{name}': expected a value in [{lo}, {hi}], got {value!r}"
        )


def _typed(name: str, value, default):
    """``value`` checked against the type of the field's ``default`` (ints widen to floats)."""

    def number(v, like):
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
        if items is None or len(value) != len(default) or None in items:
            kind = "numbers" if isinstance(default[0], float) else "integers"
            raise AntplanError(f"config field '{name}': expected [low, high] {kind}, got {value!r}")
        return tuple(items)
    v = number(value, default)
    if v is None:
        kind = "a number" if isinstance(default, float) else "an integer"
        raise AntplanError(f"config field '{name}': expected {kind}, got {value!r}")
    return v
