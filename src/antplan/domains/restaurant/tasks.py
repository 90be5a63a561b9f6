"""Restaurant tasks: the follow-up's five families, 41 tasks, and their distribution P(tau).

A task is a kind and its arguments; ``str(task)`` is the compact form ``KIND ARG...``
(``serve-water cup1 servingtable2``, ``clean mug1``, ``place knife1 cutleryshelf``) that
:meth:`Task.parse` reads. Every goal also asks for an empty hand (``(hand-free)``), as the
follow-up wraps each goal.

P(tau) follows the follow-up's label weights V = (E[clean, clear, organise] + 10 E[service]
+ 3 E[solid]) / 14, each family's expectation uniform over its tasks: a service task has
10 / (14 * 12), a solid one 3 / (14 * 6), each of the 23 others 1 / (14 * 23).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import Fields
from antplan.core.types import Atom, Goal
from antplan.domains.restaurant import model as m

TASK_SCHEMA, TASK_VERSION = "antplan.restaurant.task", 1

FAMILIES: tuple[str, ...] = ("service", "solid", "cleaning", "clear", "organising")
"""The follow-up's task families, in the order of :data:`TASKS`."""

_DRINKWARE = tuple(m.OBJECTS[o] for o in m.bits(m.DRINKWARE))
_WASHABLE = tuple(m.OBJECTS[o] for o in m.bits(m.WASHABLE))

#: kind -> (family, the allowed values of each argument, what each argument is called)
KINDS: dict[str, tuple[str, tuple[tuple[str, ...], ...], tuple[str, ...]]] = {
    "serve-water": ("service", (_DRINKWARE, m.SERVING), ("CUP", "TABLE")),
    "serve-coffee": ("service", (_DRINKWARE, m.SERVING), ("MUG", "TABLE")),
    "serve-sandwich": ("solid", (m.SERVING,), ("TABLE",)),
    "serve-fruit": ("solid", (m.SERVING,), ("TABLE",)),
    "clean": ("cleaning", (_WASHABLE,), ("OBJECT",)),
    "clear": ("clear", (m.CONTAINERS,), ("CONTAINER",)),
    "place": ("organising", (m.OBJECTS, m.CONTAINERS), ("OBJECT", "CONTAINER")),
}


@dataclass(frozen=True, order=True)
class Task:
    """One restaurant task: ``kind`` (a key of :data:`KINDS`) and its arguments (names)."""

    kind: str
    args: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "args", tuple(self.args))
        if self.kind not in KINDS:
            raise AntplanError(f"task: unknown kind '{self.kind}' (known: {', '.join(KINDS)})")
        _, allowed, names = KINDS[self.kind]
        if len(self.args) != len(allowed):
            raise AntplanError(f"task '{self}': expected '{_usage(self.kind)}'")
        for arg, ok, name in zip(self.args, allowed, names, strict=True):
            if arg not in ok:
                raise AntplanError(f"task '{self}': {name} '{arg}' is not one of {', '.join(ok)}")

    @property
    def family(self) -> str:
        """The task's family, one of :data:`FAMILIES`."""
        return KINDS[self.kind][0]

    def __str__(self) -> str:
        return " ".join((self.kind, *self.args))

    @classmethod
    def parse(cls, text: Any) -> Task:
        """A task from its compact form ``KIND ARG...`` (case and spacing are free)."""
        if not isinstance(text, str) or not text.strip():
            raise AntplanError(
                "task: expected 'KIND ARG...' (e.g. 'serve-water cup1 servingtable1'),"
                " got an empty string"
            )
        kind, *args = text.lower().split()
        if kind not in KINDS:
            usages = "; ".join(_usage(k) for k in KINDS)
            raise AntplanError(f"task '{text.strip()}': unknown kind '{kind}' (expected {usages})")
        return cls(kind, tuple(args))

    def goal(self) -> Goal:
        """The goal atoms of the task, with ``(hand-free)``."""
        return Goal((("hand-free",), *_atoms(self.kind, self.args)))

    def to_json(self) -> dict:
        """``{"schema", "version", "kind", "args"}``."""
        return {
            "schema": TASK_SCHEMA,
            "version": TASK_VERSION,
            "kind": self.kind,
            "args": list(self.args),
        }

    @classmethod
    def from_json(cls, data: Any) -> Task:
        """Inverse of :meth:`to_json`; errors name the field."""
        f = Fields(data)
        f.check_schema(TASK_SCHEMA, TASK_VERSION)
        kind = f.get("kind", str)
        args = f.get("args", list)
        for i, a in enumerate(args):
            if not isinstance(a, str):
                raise AntplanError(f"field 'args[{i}]': expected a name, got {a!r}")
        return cls(kind, tuple(args))


def _usage(kind: str) -> str:
    return " ".join((kind, *KINDS[kind][2]))


_PHRASES = {
    "serve-water": "water in {0} at {1}",
    "serve-coffee": "coffee in {0} at {1}",
    "serve-sandwich": "a sandwich (bread with orange spread) at {0}",
    "serve-fruit": "a fruit bowl (apple in bowl1) at {0}",
    "clean": "{0} clean",
    "clear": "nothing on {0}",
    "place": "{0} onto {1}",
}


def describe(task: Task) -> str:
    """``task`` in words, with its family: ``water in cup1 at servingtable1 (service)``."""
    return f"{_PHRASES[task.kind].format(*task.args)}, hand free ({task.family})"


def _atoms(kind: str, args: tuple[str, ...]) -> tuple[Atom, ...]:
    if kind == "serve-water":
        return (("has-water", args[0]), ("at", args[0], args[1]))
    if kind == "serve-coffee":
        return (("has-coffee", args[0]), ("at", args[0], args[1]))
    if kind == "serve-sandwich":
        return (("spread-applied", "bread"), ("at", "bread", args[0]))
    if kind == "serve-fruit":
        return (("in-bowl", "apple", "bowl1"), ("at", "bowl1", args[0]))
    if kind == "clean":
        return (("clean", args[0]),)
    if kind == "clear":
        return (("clear", args[0]),)
    return (("at", args[0], args[1]),)


_ORGANISING = (
    ("orangespread", "spreadshelf"),
    ("knife1", "cutleryshelf"),
    ("cup1", "cupshelf"),
    ("cup2", "cupshelf"),
    ("mug1", "cupshelf"),
    ("mug2", "cupshelf"),
    ("bowl1", "cutleryshelf"),
    ("bowl1", "dishshelf"),
    ("jar1", "cupshelf"),
    ("jar2", "cupshelf"),
    ("bread", "breadshelf"),
)

TASKS: tuple[Task, ...] = (
    *(Task("serve-water", (c, t)) for c in ("cup1", "cup2") for t in m.SERVING),
    *(Task("serve-coffee", (c, t)) for c in ("mug1", "mug2") for t in m.SERVING),
    *(Task("serve-sandwich", (t,)) for t in m.SERVING),
    *(Task("serve-fruit", (t,)) for t in m.SERVING),
    *(Task("clean", (o,)) for o in ("mug1", "mug2", "bowl1", "cup1", "cup2", "knife1")),
    *(Task("clear", (c,)) for c in (*m.SERVING, "countertop", "coffeemachine", "dishwasher")),
    *(Task("place", pair) for pair in _ORGANISING),
)
"""The follow-up's 41 tasks: service (12), solid (6), cleaning (6), clear (6), organising (11)."""


def task_distribution() -> tuple[tuple[Task, float], ...]:
    """``((task, P(task)), ...)`` over :data:`TASKS` (see the module doc); sums to 1."""
    count = {f: sum(t.family == f for t in TASKS) for f in FAMILIES}
    unit = count["cleaning"] + count["clear"] + count["organising"]
    share = {
        "service": 10.0 / (14.0 * count["service"]),
        "solid": 3.0 / (14.0 * count["solid"]),
        "cleaning": 1.0 / (14.0 * unit),
        "clear": 1.0 / (14.0 * unit),
        "organising": 1.0 / (14.0 * unit),
    }
    return tuple((t, share[t.family]) for t in TASKS)
