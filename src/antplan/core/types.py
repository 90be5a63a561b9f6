"""Actions, goals, plan results and the planner protocols with their capabilities.

Everything here is domain-neutral: a goal is a conjunction of ground PDDL atoms, an action is a
ground PDDL action ``(name, arg, ...)``, and an environment is anything that implements
:class:`PlanningEnv` (writes its PDDL, applies actions, checks goals). A planner states what it
can do in :attr:`Planner.capabilities`; callers ask for a capability, never for a name
(:mod:`antplan.planning.base` falls back to one ``solve`` per problem where a batch is missing).
"""

from __future__ import annotations

import enum
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from antplan.core.errors import AntplanError

Action = tuple[str, ...]
"""A ground PDDL action, lower case: ``("pick", "a", "red_0", "red")``."""

Atom = tuple[str, ...]
"""A ground PDDL atom: ``("in-region", "a", "red")``."""


@dataclass(frozen=True)
class Goal:
    """A conjunction of ground atoms that must all hold in the end state (order-free)."""

    atoms: tuple[Atom, ...]

    def __post_init__(self) -> None:
        atoms = tuple(sorted({tuple(a) for a in self.atoms}))
        if not atoms:
            raise AntplanError("goal: needs at least one atom")
        for atom in atoms:
            if len(atom) < 1 or not all(isinstance(t, str) and t for t in atom):
                raise AntplanError(f"goal: malformed atom {atom!r}")
        object.__setattr__(self, "atoms", atoms)

    def __str__(self) -> str:
        return " ".join("(" + " ".join(a) + ")" for a in self.atoms)


class Status(enum.Enum):
    """How a planner call ended."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    OUT_OF_MEMORY = "out-of-memory"
    UNSUPPORTED = "unsupported"
    ERROR = "error"


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planner call: a plan and its cost when ``status`` is SOLVED."""

    status: Status
    cost: int | None = None
    actions: tuple[Action, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    def to_json(self, planner: str, seconds: float) -> dict:
        """The ``antplan plan --json`` record."""
        return {
            "status": self.status.value,
            "cost": self.cost,
            "actions": [list(a) for a in self.actions],
            "planner": planner,
            "seconds": round(seconds, 6),
        }


@runtime_checkable
class PlanningEnv(Protocol):
    """What a domain's environment offers the planners (blockworld: ``Env``)."""

    def pddl_domain(self) -> str:
        """The PDDL domain text."""

    def pddl_problem(self, state: Hashable, goal: Goal) -> str:
        """The PDDL problem text for reaching ``goal`` from ``state``."""

    def apply(self, state: Hashable, action: Action) -> tuple[Hashable, int]:
        """The successor state and the action's cost; raises ``InvalidAction`` if inapplicable."""

    def satisfies(self, state: Hashable, goal: Goal) -> bool:
        """Whether every atom of ``goal`` holds in ``state``."""


class Capability(enum.Flag):
    """What a planner can do beyond solving one goal (``SOLVE``, which every planner has)."""

    SOLVE = enum.auto()
    """``solve(env, state, goal) -> PlanResult``: one optimal plan."""
    SOLVE_MANY = enum.auto()
    """``solve_many(env, state, goals) -> int64 (G,)``: optimal costs of many goals from one
    state, -1 where unsolvable (no plans)."""
    COST_MATRIX = enum.auto()
    """``cost_matrix(env, states, goals) -> int64 (N, G)``: optimal costs of every goal from
    every state, -1 where unsolvable (no plans)."""
    WAYPOINTS = enum.auto()
    """``plan_waypoints(env, state, goals) -> list[list[Waypoint] | None]``: the waypoints
    (:meth:`~antplan.core.domain.Env.waypoints`) of every goal's optimal plan from one state,
    the plan ``solve`` finds (None where unsolvable), without the plans themselves."""
    DECIDE = enum.auto()
    """``decide(env, state, task, goal, limit, keep) -> decision``: the task's optimal plan and
    Alg. 1's candidates (``env.alternate_goal_states`` of that plan, at most ``limit``) in one
    call; the decision has ``cost``, ``actions``, ``end``, ``total`` and the first ``keep``
    ``candidates`` (the plan's end state first)."""
    EXACT_DECIDE = enum.auto()
    """``exact_decide(env, state, task, goal, limit, weight) -> decision | None``: the oracle's
    choice (Alg. 1's candidates, plan cost + ``weight`` x the exact V_AP of each plan's end
    state) in one call; None where the planner leaves it to the general path."""
    EXACT_CLIMB = enum.auto()
    """``exact_climb(env, state, drawn) -> Climb``: preparation's hill-climbing on the exact
    V_AP of the env's tasks over the rounds' task indices ``drawn``, fused (the same result as
    :func:`antplan.anticipation.prepare.prepare` with the exact estimator on this planner)."""


@runtime_checkable
class Planner(Protocol):
    """An optimal planner: ``solve(env, state, goal) -> PlanResult``.

    ``capabilities`` lists what else it offers (see :class:`Capability`); a planner with
    ``SOLVE_MANY`` or ``COST_MATRIX`` also has the method of that name.
    """

    name: str
    capabilities: Capability

    def solve(self, env: PlanningEnv, state: Hashable, goal: Goal) -> PlanResult:
        """Plan from ``state`` to a state satisfying ``goal``."""


class InvalidAction(AntplanError):
    """An action whose preconditions do not hold, or which names unknown objects."""
