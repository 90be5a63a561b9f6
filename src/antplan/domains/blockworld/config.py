"""The knobs of the procedural blockworld generator, one dataclass (see docs/environment.md)."""

from __future__ import annotations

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
            if isinstance(value, tuple):
                if len(value) != 2 or value[0] > value[1] or value[0] < 0:
                    raise AntplanError(
                        f"config field '{f.name}': expected [low, high], got {value}"
                    )
        if self.locations_per_region[0] < 1 or self.white_locations[0] < 1:
            raise AntplanError("config: every region needs at least one location")
        if not 0 <= self.colour_match <= 1 or not 0 <= self.two_directive_fraction <= 1:
            raise AntplanError("config: colour_match and two_directive_fraction must be in [0, 1]")
        if self.extra_regions[1] > len(EXTRA_COLOURS):
            raise AntplanError(f"config field 'extra_regions': at most {len(EXTRA_COLOURS)}")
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
