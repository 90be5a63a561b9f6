"""The restaurant's fixed vocabulary: containers, objects, their attributes and action costs.

Facts from the authors' follow-up (RAIL-group/Task-Planning-Restaurant, branch
``roshan/ant-taskplan-shared``, ``pddl/domain.py`` and ``environments/layouts/*.json``); the
code here is ours. Every other module of the domain (simulator, PDDL, native planner, graph,
pictures) reads its names, indices and costs from this one place.

Index conventions (used by states, shards, the native planner and the graph):
- container ``c`` is ``CONTAINERS[c]`` (0..12); the robot's start pose is place ``START`` (13),
  which no object is ever at and the robot never moves back to;
- object ``o`` is ``OBJECTS[o]`` (0..11); attribute sets are bit masks over object indices.
"""

from __future__ import annotations

KITCHEN: tuple[str, ...] = (
    "fountain",
    "coffeemachine",
    "countertop",
    "breadshelf",
    "coffeeshelf",
    "spreadshelf",
    "cutleryshelf",
    "dishshelf",
    "cupshelf",
    "dishwasher",
)
SERVING: tuple[str, ...] = ("servingtable1", "servingtable2", "servingtable3")
CONTAINERS: tuple[str, ...] = KITCHEN + SERVING
START_NAME = "start"
PLACES: tuple[str, ...] = CONTAINERS + (START_NAME,)
"""Place ``p``: a container for ``p < 13``, the robot's start pose for ``p == START``."""
START = len(CONTAINERS)
N_CONTAINERS = len(CONTAINERS)
N_PLACES = len(PLACES)

OBJECTS: tuple[str, ...] = (
    "bowl1",
    "mug1",
    "mug2",
    "cup1",
    "cup2",
    "jar1",
    "jar2",
    "orangespread",
    "knife1",
    "coffeegrinds",
    "bread",
    "apple",
)
N_OBJECTS = len(OBJECTS)
OBJECT_INDEX = {name: i for i, name in enumerate(OBJECTS)}
CONTAINER_INDEX = {name: i for i, name in enumerate(CONTAINERS)}
PLACE_INDEX = {name: i for i, name in enumerate(PLACES)}

# The object types of the follow-up's PDDL (``cup mug jar ... - item``).
OBJECT_TYPE: dict[str, str] = {
    "bowl1": "bowl",
    "mug1": "mug",
    "mug2": "mug",
    "cup1": "cup",
    "cup2": "cup",
    "jar1": "jar",
    "jar2": "jar",
    "orangespread": "spread",
    "knife1": "knife",
    "coffeegrinds": "coffeegrinds",
    "bread": "bread",
    "apple": "apple",
}
OBJECT_TYPES: tuple[str, ...] = tuple(dict.fromkeys(OBJECT_TYPE.values()))


def _mask(*names: str) -> int:
    return sum(1 << OBJECT_INDEX[n] for n in names)


# Attributes (``environments/layouts/movables.json``); every object is pickable.
WASHABLE = _mask("bowl1", "mug1", "mug2", "cup1", "cup2", "knife1")
"""Objects that can be dirty (and washed); only these may have their dirty bit set."""
FILLABLE = _mask("mug1", "mug2", "cup1", "cup2", "jar1", "jar2")
"""Objects that can hold water."""
JARS = _mask("jar1", "jar2")
"""Water jars: a jar holding water refills a held fillable object at the jar's container."""
DRINKWARE = FILLABLE & ~JARS
"""Cups and mugs: what the coffee machine fills with coffee."""
ATTRIBUTES: tuple[tuple[str, int], ...] = (
    ("washable", WASHABLE),
    ("fillable", FILLABLE),
    ("jar", JARS),
    ("drinkware", DRINKWARE),
    ("spread", _mask("orangespread")),
    ("spreadable", _mask("bread")),
    ("slicable", _mask("apple")),
    ("container", _mask("bowl1")),
    ("cutting-tool", _mask("knife1")),
    ("coffee-source", _mask("coffeegrinds")),
)

# Fixed roles in the recipes.
BREAD, SPREAD, KNIFE = OBJECT_INDEX["bread"], OBJECT_INDEX["orangespread"], OBJECT_INDEX["knife1"]
APPLE, BOWL = OBJECT_INDEX["apple"], OBJECT_INDEX["bowl1"]
GRINDS = OBJECT_INDEX["coffeegrinds"]
FOUNTAIN = CONTAINER_INDEX["fountain"]
COFFEE_MACHINE = CONTAINER_INDEX["coffeemachine"]
COUNTERTOP = CONTAINER_INDEX["countertop"]
DISHWASHER = CONTAINER_INDEX["dishwasher"]
TABLES: tuple[int, ...] = tuple(CONTAINER_INDEX[t] for t in SERVING)

# Action costs (``pddl/domain.py``); a move costs the grid distance between access points.
PICK = 100
PLACE = 100
FILL = 1000
REFILL = 50
POUR = 200
DRAIN = 50
MAKE_COFFEE = 50
WASH = 200
APPLY_SPREAD = 100
MAKE_FRUIT_BOWL = 100


def bits(mask: int) -> list[int]:
    """The object indices set in ``mask``, ascending."""
    return [o for o in range(N_OBJECTS) if mask >> o & 1]
