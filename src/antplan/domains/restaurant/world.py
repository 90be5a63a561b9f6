"""The restaurant environment: floor plan, move costs, the simulator and the state encodings.

An :class:`Env` is immutable after generation. Places are :data:`model.PLACES` (containers
0..12, the robot's start pose 13); ``move_cost[a, b]`` is the integer cost of moving between
places (a metric). :meth:`Env.apply` is the reference semantics of every action (the table in
``docs/restaurant.md``); :meth:`Env.satisfies` the one reader of goal atoms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from antplan.core.domain import Column, Waypoint
from antplan.core.errors import AntplanError
from antplan.core.io import MAX_SEED, Fields
from antplan.core.types import Action, Atom, Goal, InvalidAction
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.layout import Layout, no_other_fields
from antplan.domains.restaurant.state import State, settle
from antplan.domains.restaurant.tasks import Task

ENV_SCHEMA, ENV_VERSION = "antplan.restaurant.env", 1
STATE_SCHEMA, STATE_VERSION = "antplan.restaurant.state", 1
_STATE_TAG = 0x7E57A
"""Mixed into the seed of :meth:`Env.sample_states` (keeps its stream apart from others)."""
MAX_SAMPLE_STATES = 100_000
P_JAR_WATER = 0.5
"""Probability that each jar holds water in :meth:`Env.sample_states` (the states datagen
labels): a jar of water parked near where it is needed (``refill`` 50 instead of ``fill``
1000) is the saving the follow-up's service candidates offer, and an estimator trained
without such states cannot value it (docs/results-restaurant.md measures both)."""
_JAR_TAG = 0x7E57B
"""Most states :meth:`Env.sample_states` makes at once (each is a Python object)."""
MAX_MOVE_COST = 10**9
"""Largest move cost an environment file may hold."""
_GOAL_SPECS, _MAX_GOAL_SPECS = "restaurant.goal_specs", 20_000
_FLAGS = ("machine_water", "sandwich", "fruit")
"""Bits of the ``flags`` shard column, lowest first."""


FAMILY_MIX: tuple[tuple[str, int, bool], ...] = (
    ("service", 20, True),
    ("solid", 3, False),
    ("cleaning", 5, False),
    ("clear", 3, False),
    ("organising", 9, False),
)
"""The follow-up's evaluation mix (``scripts/evaluate_anticipation.py``): tasks per 40-task
sequence by family, and whether the family is drawn with replacement."""


def mix_counts(n: int) -> list[int]:
    """Tasks per family of an ``n``-task sequence (:data:`FAMILY_MIX` order): the mix scaled
    to ``n``, largest remainders (then family order) rounding up; exactly the mix at 40."""
    total = sum(k for _, k, _ in FAMILY_MIX)
    share = [n * k / total for _, k, _ in FAMILY_MIX]
    counts = [int(x) for x in share]
    order = sorted(range(len(share)), key=lambda i: (counts[i] - share[i], i))
    for i in order[: n - sum(counts)]:
        counts[i] += 1
    return counts


@dataclass(frozen=True)
class GoalSpec:
    """A goal resolved to indices and masks (:meth:`Env.goal_spec`); ``conflict`` says why no
    state satisfies it (or is empty)."""

    hand_free: bool = False
    at: tuple[tuple[int, int], ...] = ()
    water: int = 0
    coffee: int = 0
    empty: int = 0
    clean: int = 0
    dirty: int = 0
    sandwich: bool = False
    fruit: bool = False
    clear: int = 0
    """Bit mask over container indices."""
    machine: bool | None = None
    conflict: str = ""


def _name_index(names: tuple[str, ...]) -> dict[str, int]:
    return {n: i for i, n in enumerate(names)}


_OBJ = _name_index(m.OBJECTS)
_CON = _name_index(m.CONTAINERS)
_PLACE = _name_index(m.PLACES)


def _lookup(table: dict[str, int], name: Any, what: str, known: tuple[str, ...]) -> int:
    i = table.get(name.lower()) if isinstance(name, str) else None
    if i is None:
        raise AntplanError(f"unknown {what} '{name}' (known: {', '.join(known)})")
    return i


def obj(name: Any) -> int:
    """The index of object ``name`` (case-insensitive)."""
    return _lookup(_OBJ, name, "object", m.OBJECTS)


def container(name: Any) -> int:
    """The index of container ``name`` (the start pose is not a container)."""
    return _lookup(_CON, name, "container", m.CONTAINERS)


def place(name: Any) -> int:
    """The index of place ``name`` (a container or ``start``)."""
    return _lookup(_PLACE, name, "place", m.PLACES)


def _need(ok: bool, why: str) -> None:
    if not ok:
        raise InvalidAction(why)


def _has(mask: int, o: int) -> bool:
    return bool(mask >> o & 1)


def _loads(state: State) -> list[int]:
    """The number of objects standing on each container."""
    load = [0] * m.N_CONTAINERS
    for c in state.where:
        load[c] += c >= 0
    return load


RELOCATE_CAPACITY = 5
"""Most objects annealing's proposals and the alternate goal states leave on one container.
The follow-up has no limit. Ours was set when the exact planner had a node limit that a
``clear`` of 8-9 objects on one container exceeded (unlimited annealing with the paper-scale
estimator piles that many); the planner now plans all 12 on one container in milliseconds
(docs/restaurant.md), and the capacity stays because it shapes the candidates and the
preparations of the recorded results. Random start states hold at most 2 per container
(``max_objects``)."""


@dataclass(eq=False)
class Env:
    """A generated restaurant: floor plan, move costs, initial state and task distribution."""

    seed: int
    config: RestaurantConfig
    layout: Layout
    move_cost: np.ndarray
    """``(14, 14)`` int64 move costs between places (metric)."""
    initial_state: State
    tasks: tuple[tuple[Task, float], ...] = ()
    """The task distribution: ``((Task, probability), ...)``."""
    memo: dict = field(default_factory=dict, repr=False)
    """Derived data computed once per environment, keyed by a prefixed name."""
    domain: ClassVar[str] = "restaurant"

    place_names: ClassVar[tuple[str, ...]] = m.PLACES

    # -- PlanningEnv protocol --------------------------------------------------------------
    def pddl_domain(self) -> str:
        from antplan.domains.restaurant.pddl import domain_text

        return domain_text()

    def pddl_problem(self, state: State, goal: Goal) -> str:
        from antplan.domains.restaurant.pddl import problem_text

        return problem_text(self, state, goal)

    def apply(self, state: State, action: Action) -> tuple[State, int]:
        """The successor of ``state`` under one ground action and its cost (names are
        case-insensitive); an inapplicable action raises :class:`InvalidAction` saying why."""
        if not action:
            raise InvalidAction("empty action")
        verb = str(action[0]).lower()
        entry = _ACTIONS.get(verb)
        if entry is None or len(action) - 1 != len(entry[0]):
            raise InvalidAction(f"unknown action or wrong arity: {tuple(action)}")
        kinds, fn = entry
        try:
            args = [_ARG_READERS[k](a) for k, a in zip(kinds, action[1:], strict=True)]
        except AntplanError as exc:
            raise InvalidAction(f"{tuple(action)}: {exc}") from None
        try:
            return fn(self, state, *args)
        except InvalidAction as exc:
            raise InvalidAction(f"{tuple(action)}: {exc}") from None

    def satisfies(self, state: State, goal: Goal) -> bool:
        """Whether every atom of ``goal`` holds in ``state`` (a goal no state meets: False)."""
        g = self.goal_spec(goal, check=False)
        if g.conflict or (g.hand_free and state.held != -1):
            return False
        where = state.where
        if any(where[o] != c for o, c in g.at):
            return False
        if g.water & ~state.water or g.coffee & ~state.coffee or g.dirty & ~state.dirty:
            return False
        if g.empty & (state.water | state.coffee) or g.clean & state.dirty:
            return False
        if (g.sandwich and not state.sandwich) or (g.fruit and not state.fruit):
            return False
        if g.clear and any(c >= 0 and g.clear >> c & 1 for c in where):
            return False
        return g.machine is None or g.machine == state.machine_water

    # -- goals ------------------------------------------------------------------------------
    def check_goal(self, goal: Goal) -> None:
        """Raise :class:`AntplanError` for unknown atoms or names, or a goal no state meets."""
        self.goal_spec(goal)

    def goal_spec(self, goal: Goal, check: bool = True) -> GoalSpec:
        """``goal`` resolved to indices (cached in ``memo``); unknown predicates or names
        raise :class:`AntplanError`, and so does a conflict unless ``check=False``."""
        cache = self.memo.setdefault(_GOAL_SPECS, {})
        spec = cache.get(goal)
        if spec is None:
            from antplan.domains.restaurant.goals import parse_goal

            spec = parse_goal(goal)
            if len(cache) >= _MAX_GOAL_SPECS:
                cache.clear()
            cache[goal] = spec
        if check and spec.conflict:
            raise AntplanError(spec.conflict)
        return spec

    def state_goal(self, state: State) -> Goal:
        """The exact-state goal: every placed object's container, the hand (if free), dirt of
        every washable, the contents of every fillable, the coffee machine's tank, and the
        served products that are there (a goal cannot ask for their absence, and no optimal
        plan makes one it is not asked for: each costs a recipe)."""
        atoms: list[Atom] = [
            ("at", m.OBJECTS[o], m.CONTAINERS[c]) for o, c in enumerate(state.where) if c >= 0
        ]
        if state.held == -1:
            atoms.append(("hand-free",))
        for o in m.bits(m.WASHABLE):
            atoms.append(("dirty" if _has(state.dirty, o) else "clean", m.OBJECTS[o]))
        for o in m.bits(m.FILLABLE):
            if _has(state.water, o):
                atoms.append(("has-water", m.OBJECTS[o]))
            elif _has(state.coffee, o):
                atoms.append(("has-coffee", m.OBJECTS[o]))
            else:
                atoms.append(("empty", m.OBJECTS[o]))
        atoms.append(("machine-water",) if state.machine_water else ("machine-dry",))
        if state.sandwich:
            atoms.append(("spread-applied", m.OBJECTS[m.BREAD]))
        if state.fruit:
            atoms.append(("in-bowl", m.OBJECTS[m.APPLE], m.OBJECTS[m.BOWL]))
        return Goal(tuple(atoms))

    def check_task(self, task: Task) -> None:
        """Raise :class:`AntplanError` unless ``task`` is a restaurant task some state meets."""
        if not isinstance(task, Task):
            raise AntplanError(f"task: expected a restaurant task, got {type(task).__name__}")
        self.check_goal(task.goal())

    # -- states -----------------------------------------------------------------------------
    def check_state(self, state: State) -> None:
        """Raise :class:`AntplanError` unless ``state`` is a valid state (one line)."""
        if type(state) is State and state.plainly_valid():
            return
        if not isinstance(state, State):
            raise AntplanError(f"state: expected a restaurant State, got {type(state).__name__}")
        if not isinstance(state.where, tuple) or not all(_int(c) for c in state.where):
            raise AntplanError("state: where must be a tuple of container indices")
        for name in ("robot", "held", "dirty", "water", "coffee"):
            if not _int(getattr(state, name)):
                raise AntplanError(f"state: {name} must be an integer")
        for name in _FLAGS:
            if not isinstance(getattr(state, name), bool):
                raise AntplanError(f"state: {name} must be true or false")
        problems = state.problems()
        if problems:
            raise AntplanError(f"state: {problems[0]}")

    def settle(self, state: State) -> State:
        """The state the next task starts from (:func:`state.settle`)."""
        return settle(state)

    def room_of(self, place: int) -> int:
        """0 for a kitchen place (the start pose included), 1 for a serving table."""
        if not 0 <= place < m.N_PLACES:
            raise AntplanError(f"place index {place}: expected 0-{m.N_PLACES - 1}")
        return 1 if place in m.TABLES else 0

    def state_to_json(self, state: State) -> dict:
        names = m.OBJECTS
        return {
            "schema": STATE_SCHEMA,
            "version": STATE_VERSION,
            "where": {
                names[o]: (m.CONTAINERS[c] if c >= 0 else None) for o, c in enumerate(state.where)
            },
            "robot": m.PLACES[state.robot],
            "held": names[state.held] if state.held >= 0 else None,
            "dirty": [names[o] for o in m.bits(state.dirty)],
            "water": [names[o] for o in m.bits(state.water)],
            "coffee": [names[o] for o in m.bits(state.coffee)],
            "machine_water": state.machine_water,
            "sandwich": state.sandwich,
            "fruit": state.fruit,
        }

    def state_from_json(self, data: Any) -> State:
        """Inverse of :meth:`state_to_json`, checked; errors name the field."""
        state = State(**_state_fields(data))
        self.check_state(state)
        return state

    def random_state(self, rng: np.random.Generator) -> State:
        """A start state of a task sequence, the follow-up's scheme: the objects shuffled, each
        container but the fountain takes the next 0..``max_objects`` of them in order (kitchen,
        then serving room; the last table takes the rest, up to :data:`RELOCATE_CAPACITY`, and
        what is left goes to the least loaded containers, first in order), every washable dirty
        with ``p_dirty``, the tank filled with ``p_machine_water``, nothing filled, robot at
        start."""
        cfg = self.config
        order = [int(o) for o in rng.permutation(m.N_OBJECTS)]
        targets = [c for c in range(m.N_CONTAINERS) if c != m.FOUNTAIN]
        where = [0] * m.N_OBJECTS
        pos = 0
        for k, c in enumerate(targets):
            n = len(order) - pos
            if k < len(targets) - 1:
                n = min(int(rng.integers(0, cfg.max_objects + 1)), n)
            for o in order[pos : pos + n]:
                where[o] = c
            pos += n
        load = [where.count(c) for c in range(m.N_CONTAINERS)]
        for o in order[pos - n + RELOCATE_CAPACITY :] if n > RELOCATE_CAPACITY else ():
            c = min(targets, key=lambda k: (load[k], k))  # the follow-up's pile, spread
            load[where[o]] -= 1
            load[c] += 1
            where[o] = c
        dirty = sum(1 << o for o in m.bits(m.WASHABLE) if rng.random() < cfg.p_dirty)
        machine = bool(rng.random() < cfg.p_machine_water)
        return State(tuple(where), m.START, -1, dirty, 0, 0, machine)

    def sample_states(self, n: int) -> list[State]:
        """``n`` states to label: every object at a uniformly random container, washables dirty
        with ``p_dirty``, the tank filled with ``p_machine_water``, each jar holding water with
        :data:`P_JAR_WATER` (no other object filled), hand free, the robot at a uniformly
        random container.

        State ``i`` is row ``i`` of an ``(n, 20)`` uniform matrix drawn from a stream seeded
        by ``seed`` alone (12 object columns, 6 washable, 1 tank, 1 robot) and of an ``(n, 2)``
        one (the jars) from a second, so it depends on ``(seed, i)`` only, not on ``n``.
        """
        if not 0 <= n <= MAX_SAMPLE_STATES:
            raise AntplanError(
                f"states: expected 0 to {MAX_SAMPLE_STATES:,} per environment, got {n:,}"
            )
        cfg, k = self.config, m.N_CONTAINERS
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), _STATE_TAG]))
        wash = m.bits(m.WASHABLE)
        u = rng.random((n, m.N_OBJECTS + len(wash) + 2))
        where = np.minimum((u[:, : m.N_OBJECTS] * k).astype(np.int64), k - 1)
        bits = np.array([1 << o for o in wash], dtype=np.int64)
        dirty = ((u[:, m.N_OBJECTS : m.N_OBJECTS + len(wash)] < cfg.p_dirty) * bits).sum(axis=1)
        machine = u[:, -2] < cfg.p_machine_water
        robot = np.minimum((u[:, -1] * k).astype(np.int64), k - 1)
        jars = np.array([1 << o for o in m.bits(m.JARS)], dtype=np.int64)
        jar_rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), _JAR_TAG]))
        water = ((jar_rng.random((n, len(jars))) < P_JAR_WATER) * jars).sum(axis=1)
        rows = zip(where.tolist(), robot.tolist(), dirty.tolist(), water.tolist(),
                   machine.tolist(), strict=True)  # fmt: skip
        return [State(tuple(w), r, -1, d, wa, 0, bool(mw)) for w, r, d, wa, mw in rows]

    # -- Alg. 1 candidates and preparation waypoints ----------------------------------------
    def alternate_goal_states(
        self,
        state: State,
        task: Task,
        plan: Sequence[Action],
        end: State,
        limit: int,
        generator: str = "alg1",
    ) -> list[State]:
        """G_tau of Alg. 1 (:mod:`antplan.domains.restaurant.goals`), widened by ``generator``
        (``alg1``, ``followup:K``, ``wide:K``: :mod:`~antplan.domains.restaurant.candidates`);
        at most ``limit`` states, the plan's end state first, and no other that stacks more
        than :data:`RELOCATE_CAPACITY` objects on a container that holds fewer in the end state
        (see there)."""
        from antplan.domains.restaurant.candidates import parse, widen
        from antplan.domains.restaurant.goals import alternate_goal_states, manipulated_objects

        spec = parse(generator)
        base = alternate_goal_states(self, state, task, plan, end, limit)
        if spec.k:
            base = widen(self, state, task, base, manipulated_objects(plan), spec, limit)
        room = [max(RELOCATE_CAPACITY, n) for n in _loads(base[0])]
        return [base[0], *(c for c in base[1:] if all(map(int.__le__, _loads(c), room)))]

    def waypoints(self, state: State, plan: Sequence[Action]) -> list[Waypoint]:
        """The state after every ``place`` along ``plan`` (hand empty), with the cost so far."""
        out, cost = [], 0
        for i, action in enumerate(plan):
            state, c = self.apply(state, tuple(action))
            cost += c
            if str(action[0]).lower() == "place":
                out.append(Waypoint(state, cost, i + 1))
        return out

    def plan_end(self, state: State, plan: Sequence[Action]) -> State:
        """Where ``plan`` ends from ``state``, preconditions unchecked (the fast path;
        :func:`antplan.planning.simulate.simulate` checks them)."""
        return _replay(state, plan)

    # -- preparation proposals and the task mix -------------------------------------------
    def relocate(self, state: State, rng: np.random.Generator) -> State:
        """Simulated annealing's proposal (the follow-up's ``change_state``): one uniformly
        random placed object onto a uniformly random other container holding fewer than
        :data:`RELOCATE_CAPACITY` objects, the robot there; a jar is filled with water on the
        way (``fill_up_jar_n_place``). Dirt, the tank and the hand stay (the follow-up's
        "place and clean" does not clean). Nothing placed, or nowhere to go: ``state``."""
        placed = [o for o, c in enumerate(state.where) if c >= 0]
        if not placed:
            return state
        o = placed[int(rng.integers(len(placed)))]
        load = _loads(state)
        room = [
            c for c in range(m.N_CONTAINERS) if c != state.where[o] and load[c] < RELOCATE_CAPACITY
        ]
        if not room:
            return state
        c = room[int(rng.integers(len(room)))]
        where = state.where[:o] + (c,) + state.where[o + 1 :]
        water = state.water | (1 << o if _has(m.JARS, o) else 0)
        s = state  # the fields in order (dataclasses.replace costs a third of a proposal)
        return State(where, c, s.held, s.dirty, water, s.coffee, s.machine_water, s.sandwich,
                     s.fruit)  # fmt: skip

    def stepping_stones(self, start: State, target: State, size: int) -> list[State]:
        """States from ``start`` to ``target`` (last; robot aside) that each change at most
        ``size`` objects' places or water (grouped by where they stand in ``start``), for
        preparation's optimal legs: an exact plan for 10-12 relocated objects at once can take
        seconds, legs of 6 milliseconds. Dirt, the tank and the hand as ``target``."""
        changed = [
            o
            for o in range(m.N_OBJECTS)
            if start.where[o] != target.where[o] or (start.water ^ target.water) >> o & 1
        ]
        changed.sort(key=lambda o: (start.where[o], o))
        out, here = [], start
        for i in range(size, len(changed), max(size, 1)):
            where, water = list(here.where), here.water
            for o in changed[i - size : i]:
                where[o], water = target.where[o], water & ~(1 << o) | target.water & 1 << o
            here = replace(target, where=tuple(where), water=water, robot=target.robot)
            out.append(here)
        return [*out, target]

    def sequence_tasks(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` task indices (into ``tasks``) with the follow-up's family mix: per 40 tasks
        20 service, 3 solid, 5 cleaning, 3 clear, 9 organising (other ``n``: in proportion,
        largest remainders first), each drawn uniformly within its family (service with
        replacement, the others without while the family lasts, as the follow-up's
        ``get_tasks``), then shuffled: int64 (n,)."""
        if not _int(n) or n < 0:
            raise AntplanError(f"sequence length: expected an integer >= 0, got {n!r}")
        out: list[int] = []
        for (family, _, again), k in zip(FAMILY_MIX, mix_counts(n), strict=True):
            idx = [i for i, (t, _) in enumerate(self.tasks) if t.family == family]
            if k and not idx:
                raise AntplanError(f"environment {self.seed}: the task mix needs a {family} task")
            if k:
                out += rng.choice(idx, size=k, replace=again or k > len(idx)).tolist()
        return rng.permutation(np.array(out, dtype=np.int64))

    # -- ground actions -----------------------------------------------------------------------
    def ground_actions(self) -> tuple[Action, ...]:
        """Every well-typed ground action: moves (from place ascending, to container
        ascending), pick and place (object-major), fill, refill (object, jar, container),
        pour, drain, make-coffee, wash (object ascending), apply-spread, make-fruit-bowl."""
        return GROUND_ACTIONS

    def applicable_actions(self, state: State) -> list[Action]:
        """The ground actions whose preconditions hold in ``state``, in ground order."""
        return _applicable(state)

    # -- shard columns ------------------------------------------------------------------------
    def state_columns(self) -> tuple[Column, ...]:
        """``where`` (12 container indices, -1 held), ``robot``, ``held`` (-1: none), the masks
        ``dirty``, ``water``, ``coffee`` and ``flags`` (bit 0 tank, 1 sandwich, 2 fruit)."""
        return (
            Column("where", "list<int16>", m.N_OBJECTS),
            *(Column(name, "int16") for name in ("robot", "held", "dirty", "water", "coffee")),
            Column("flags", "int16"),
        )

    def encode_states(self, states: Sequence[State]) -> dict[str, np.ndarray]:
        n = len(states)
        out = {"where": np.array([s.where for s in states], dtype=np.int16).reshape(n, m.N_OBJECTS)}
        for name in ("robot", "held", "dirty", "water", "coffee"):
            out[name] = np.array([getattr(s, name) for s in states], dtype=np.int16)
        out["flags"] = np.array(
            [sum(getattr(s, f) << i for i, f in enumerate(_FLAGS)) for s in states], dtype=np.int16
        )
        return out

    def decode_states(self, columns: Mapping[str, np.ndarray]) -> list[State]:
        """Inverse of :meth:`encode_states`, every state checked (errors name the row)."""
        where = np.asarray(columns["where"]).tolist()
        scalars = {k: np.asarray(columns[k]).tolist() for k in ("robot", "held", "dirty")}
        scalars |= {k: np.asarray(columns[k]).tolist() for k in ("water", "coffee", "flags")}
        states = []
        for i in range(len(scalars["robot"])):
            flags = scalars["flags"][i]
            state = State(
                tuple(where[i]),
                *(scalars[k][i] for k in ("robot", "held", "dirty", "water", "coffee")),
                *(bool(flags >> b & 1) for b in range(len(_FLAGS))),
            )
            try:
                if flags >> len(_FLAGS) or flags < 0:
                    raise AntplanError(f"flags: unknown bits in {flags}")
                self.check_state(state)
            except AntplanError as exc:
                raise AntplanError(f"row {i}: {exc}") from None
            states.append(state)
        return states

    def describe(self) -> str:
        """A one-line summary of the environment."""
        kitchen, serving = (r.rect for r in self.layout.rooms)
        off = self.move_cost[~np.eye(m.N_PLACES, dtype=bool)]
        return (
            f"environment {self.seed}: restaurant {serving[2]:.1f} x"
            f" {max(kitchen[3], serving[3]):.1f} m (kitchen {kitchen[2] - kitchen[0]:.1f} x"
            f" {kitchen[3] - kitchen[1]:.1f}, serving room {serving[2] - serving[0]:.1f} x"
            f" {serving[3] - serving[1]:.1f}), {m.N_CONTAINERS} containers,"
            f" {m.N_OBJECTS} objects, {len(self.tasks)} tasks, move costs"
            f" {int(off.min())}-{int(off.max())}"
        )

    def describe_task(self, task: Task) -> str:
        """What ``task`` asks for, in words (:func:`tasks.describe`)."""
        from antplan.domains.restaurant.tasks import describe

        return describe(task)

    def robot_place(self, state: State) -> str:
        """The name of the place where the robot stands."""
        return m.PLACES[state.robot]

    # -- serialisation ----------------------------------------------------------------------
    def to_json(self) -> dict:
        return {
            "schema": ENV_SCHEMA,
            "version": ENV_VERSION,
            "seed": self.seed,
            "config": self.config.to_json(),
            "layout": self.layout.to_json(),
            "places": list(m.PLACES),
            "move_cost": self.move_cost.tolist(),
            "initial_state": self.state_to_json(self.initial_state),
            "tasks": [{"task": str(t), "probability": p} for t, p in self.tasks],
        }

    @classmethod
    def from_json(cls, data: Any) -> Env:
        """Inverse of :meth:`to_json`, every section checked; errors name the field."""
        f = Fields(data)
        f.check_schema(ENV_SCHEMA, ENV_VERSION)
        no_other_fields(f, _ENV_FIELDS)
        seed = f.get("seed", int)
        if not 0 <= seed <= MAX_SEED:
            raise AntplanError(f"field 'seed': expected an integer in [0, 2^63), got {seed}")
        try:
            config = RestaurantConfig.from_json(f.get("config", dict))
        except AntplanError as exc:
            raise AntplanError(f"field 'config': {exc}") from None
        layout = Layout.from_json(f.get("layout", dict))
        if f.get("places", list) != list(m.PLACES):
            raise AntplanError(f"field 'places': expected {', '.join(m.PLACES)}")
        env = cls(seed, config, layout, cost_matrix(f.get("move_cost", list)), State(()))
        try:
            env.initial_state = env.state_from_json(f.get("initial_state", dict))
        except AntplanError as exc:
            raise AntplanError(f"field 'initial_state': {exc}") from None
        env.tasks = _tasks_from_json(env, f.get("tasks", list))
        return env


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def cost_matrix(rows: Any, name: str = "move_cost") -> np.ndarray:
    """A checked ``(14, 14)`` move cost matrix: non-negative integers, symmetric, zero
    diagonal, positive elsewhere, metric-closed."""
    n = m.N_PLACES
    if (
        not isinstance(rows, list)
        or len(rows) != n
        or any(not isinstance(r, list) or len(r) != n for r in rows)
    ):
        raise AntplanError(f"field '{name}': expected a {n} x {n} matrix")
    if not all(_int(x) and 0 <= x <= MAX_MOVE_COST for r in rows for x in r):
        raise AntplanError(f"field '{name}': entries must be integers in [0, {MAX_MOVE_COST:,}]")
    cost = np.array(rows, dtype=np.int64)
    if not (cost == cost.T).all():
        raise AntplanError(f"field '{name}': must be symmetric")
    off = ~np.eye(n, dtype=bool)
    if cost.diagonal().any() or (cost[off] < 1).any():
        raise AntplanError(f"field '{name}': expected a zero diagonal and entries >= 1 elsewhere")
    for k in range(n):
        if (cost > cost[:, k : k + 1] + cost[k : k + 1, :]).any():
            raise AntplanError(f"field '{name}': violates the triangle inequality (via {k})")
    return cost


def _tasks_from_json(env: Env, items: list) -> tuple[tuple[Task, float], ...]:
    tasks: list[tuple[Task, float]] = []
    for i, tj in enumerate(items):
        tf = Fields(tj, f"tasks[{i}]")
        try:
            task = Task.parse(tf.get("task", str))
            env.check_task(task)
        except AntplanError as exc:
            raise AntplanError(f"field 'tasks[{i}]': {exc}") from None
        p = tf.get("probability", (int, float))
        if not 0 < p <= 1:
            raise AntplanError(f"field 'tasks[{i}].probability': expected a value in (0, 1]")
        tasks.append((task, float(p)))
    if len({t for t, _ in tasks}) != len(tasks):
        raise AntplanError("field 'tasks': names a task twice")
    if tasks and abs(sum(p for _, p in tasks) - 1.0) > 1e-9:
        raise AntplanError("field 'tasks': probabilities must sum to 1")
    return tuple(tasks)


# -- the action table -------------------------------------------------------------------------
def _move(env: Env, s: State, a: int, c: int) -> tuple[State, int]:
    _need(s.robot == a, f"robot is at {m.PLACES[s.robot]}, not {m.PLACES[a]}")
    _need(c != m.START, "the robot never moves back to its start pose")
    _need(c != a, f"robot is already at {m.PLACES[c]}")
    return replace(s, robot=c), int(env.move_cost[a, c])


def _at(s: State, c: int) -> None:
    _need(s.robot == c, f"robot is at {m.PLACES[s.robot]}, not {m.CONTAINERS[c]}")


def _holds(s: State, o: int) -> None:
    held = m.OBJECTS[s.held] if s.held >= 0 else "nothing"
    _need(s.held == o, f"robot holds {held}, not {m.OBJECTS[o]}")


def _pick(env: Env, s: State, o: int, c: int) -> tuple[State, int]:
    _need(s.held == -1, f"hand is not free (holds {m.OBJECTS[s.held]})")
    _at(s, c)
    _need(s.where[o] == c, f"{m.OBJECTS[o]} is not at {m.CONTAINERS[c]}")
    where = s.where[:o] + (-1,) + s.where[o + 1 :]
    return replace(s, where=where, held=o), m.PICK


def _place(env: Env, s: State, o: int, c: int) -> tuple[State, int]:
    _holds(s, o)
    _at(s, c)
    where = s.where[:o] + (c,) + s.where[o + 1 :]
    return replace(s, where=where, held=-1), m.PLACE


def _fillable_empty_clean(s: State, o: int) -> None:
    name = m.OBJECTS[o]
    _need(_has(m.FILLABLE, o), f"{name} cannot hold water")
    _need(not _has(s.dirty, o), f"{name} is dirty")
    _need(not _has(s.water | s.coffee, o), f"{name} is not empty")


def _fill(env: Env, s: State, o: int) -> tuple[State, int]:
    _holds(s, o)
    _fillable_empty_clean(s, o)
    _at(s, m.FOUNTAIN)
    return replace(s, water=s.water | 1 << o), m.FILL


def _refill(env: Env, s: State, o: int, j: int, c: int) -> tuple[State, int]:
    _holds(s, o)
    _fillable_empty_clean(s, o)
    _need(_has(m.JARS, j), f"{m.OBJECTS[j]} is not a jar")
    _need(s.where[j] == c, f"{m.OBJECTS[j]} is not at {m.CONTAINERS[c]}")
    _at(s, c)
    _need(_has(s.water, j), f"{m.OBJECTS[j]} holds no water")
    return replace(s, water=s.water | 1 << o), m.REFILL


def _pour(env: Env, s: State, o: int) -> tuple[State, int]:
    _holds(s, o)
    _need(_has(s.water, o), f"{m.OBJECTS[o]} holds no water")
    _at(s, m.COFFEE_MACHINE)
    return replace(s, water=s.water & ~(1 << o), machine_water=True), m.POUR


def _drain(env: Env, s: State, o: int) -> tuple[State, int]:
    _holds(s, o)
    _need(_has(s.water, o), f"{m.OBJECTS[o]} holds no water")
    _at(s, m.FOUNTAIN)
    return replace(s, water=s.water & ~(1 << o)), m.DRAIN


def _make_coffee(env: Env, s: State, o: int) -> tuple[State, int]:
    name = m.OBJECTS[o]
    _need(_has(m.DRINKWARE, o), f"{name} is not a cup or mug")
    _need(s.where[o] == m.COFFEE_MACHINE, f"{name} is not at the coffeemachine")
    _at(s, m.COFFEE_MACHINE)
    _need(s.machine_water, "the coffeemachine has no water")
    _need(s.where[m.GRINDS] == m.COFFEE_MACHINE, "coffeegrinds is not at the coffeemachine")
    _need(not _has(s.dirty, o), f"{name} is dirty")
    _need(not _has(s.water | s.coffee, o), f"{name} is not empty")
    bit = 1 << o
    return replace(
        s, coffee=s.coffee | bit, dirty=s.dirty | bit, machine_water=False
    ), m.MAKE_COFFEE


def _wash(env: Env, s: State, o: int) -> tuple[State, int]:
    _need(_has(s.dirty, o), f"{m.OBJECTS[o]} is not dirty")
    _need(s.where[o] == m.DISHWASHER, f"{m.OBJECTS[o]} is not at the dishwasher")
    _at(s, m.DISHWASHER)
    return replace(s, dirty=s.dirty & ~(1 << o)), m.WASH


def _recipe(s: State, a: int, b: int, knife: int, want: tuple[int, int, int]) -> None:
    _need((a, b, knife) == want, "expected " + " ".join(m.OBJECTS[o] for o in want))
    _at(s, m.COUNTERTOP)
    for o in (a, b):
        _need(s.where[o] == m.COUNTERTOP, f"{m.OBJECTS[o]} is not at the countertop")
    _holds(s, knife)
    _need(not _has(s.dirty, knife), f"{m.OBJECTS[knife]} is dirty")


def _apply_spread(env: Env, s: State, a: int, b: int, k: int) -> tuple[State, int]:
    _recipe(s, a, b, k, (m.BREAD, m.SPREAD, m.KNIFE))
    _need(not s.sandwich, "the spread is already applied")
    return replace(s, sandwich=True, dirty=s.dirty | 1 << m.KNIFE), m.APPLY_SPREAD


def _make_fruit_bowl(env: Env, s: State, a: int, b: int, k: int) -> tuple[State, int]:
    _recipe(s, a, b, k, (m.APPLE, m.BOWL, m.KNIFE))
    _need(not _has(s.dirty, m.BOWL), "bowl1 is dirty")
    dirty = s.dirty | 1 << m.KNIFE | 1 << m.BOWL
    return replace(s, fruit=True, dirty=dirty), m.MAKE_FRUIT_BOWL


_ARG_READERS = {"O": obj, "C": container, "P": place}
_ACTIONS: dict[str, tuple[str, Any]] = {
    "move": ("PP", _move),
    "pick": ("OC", _pick),
    "place": ("OC", _place),
    "fill": ("O", _fill),
    "refill": ("OOC", _refill),
    "pour": ("O", _pour),
    "drain": ("O", _drain),
    "make-coffee": ("O", _make_coffee),
    "wash": ("O", _wash),
    "apply-spread": ("OOO", _apply_spread),
    "make-fruit-bowl": ("OOO", _make_fruit_bowl),
}
"""verb -> (argument kinds: O object, C container, P place; the precondition/effect function)."""


# -- reading states, fast replay, ground actions ----------------------------------------------
def _names_field(f: Fields, key: str, allowed: int) -> int:
    """A list of object names as a mask (each must be allowed for ``key``)."""
    mask = 0
    for i, name in enumerate(f.get(key, list, [])):
        try:
            o = obj(name)
        except AntplanError as exc:
            raise AntplanError(f"field '{key}[{i}]': {exc}") from None
        if not _has(allowed, o):
            raise AntplanError(f"field '{key}[{i}]': {m.OBJECTS[o]} cannot be {key}")
        mask |= 1 << o
    return mask


_STATE_FIELDS = ("schema", "version", "where", "robot", "held", "dirty", "water", "coffee")
_STATE_FIELDS += _FLAGS
_ENV_FIELDS = ("schema", "version", "seed", "config", "layout", "places", "move_cost")
_ENV_FIELDS += ("initial_state", "tasks")


def _state_fields(data: Any) -> dict[str, Any]:
    """The keyword arguments of :class:`State` from its JSON document; errors name the field."""
    f = Fields(data)
    f.check_schema(STATE_SCHEMA, STATE_VERSION)
    no_other_fields(f, _STATE_FIELDS)
    where_f = f.sub("where")
    if sorted(k.lower() for k in where_f.data) != sorted(m.OBJECTS):
        raise AntplanError(f"field 'where': must name every object once ({', '.join(m.OBJECTS)})")
    where = [0] * m.N_OBJECTS
    for name, c in where_f.data.items():
        if c is not None and not isinstance(c, str):
            raise AntplanError(f"field 'where.{name}': expected a container name or null")
        try:
            where[obj(name)] = -1 if c is None else container(c)
        except AntplanError as exc:
            raise AntplanError(f"field 'where.{name}': {exc}") from None
    out: dict[str, Any] = {"where": tuple(where)}
    try:
        out["robot"] = place(f.get("robot", str))
    except AntplanError as exc:
        raise AntplanError(f"field 'robot': {exc}") from None
    held = f.get("held", (str, type(None)), None)
    try:
        out["held"] = -1 if held is None else obj(held)
    except AntplanError as exc:
        raise AntplanError(f"field 'held': {exc}") from None
    out["dirty"] = _names_field(f, "dirty", m.WASHABLE)
    out["water"] = _names_field(f, "water", m.FILLABLE)
    out["coffee"] = _names_field(f, "coffee", m.DRINKWARE)
    out["machine_water"] = f.get("machine_water", bool)
    out["sandwich"] = f.get("sandwich", bool, False)
    out["fruit"] = f.get("fruit", bool, False)
    return out


def _replay(state: State, plan: Sequence[Action]) -> State:
    """``plan``'s effects from ``state`` without their preconditions."""
    where, robot, held = list(state.where), state.robot, state.held
    dirty, water, coffee = state.dirty, state.water, state.coffee
    tank, sandwich, fruit = state.machine_water, state.sandwich, state.fruit
    for action in plan:
        verb = str(action[0]).lower()
        if verb == "move":
            robot = place(action[2])
        elif verb == "pick":
            held = obj(action[1])
            where[held] = -1
        elif verb == "place":
            where[obj(action[1])], held = container(action[2]), -1
        elif verb in ("fill", "refill"):
            water |= 1 << obj(action[1])
        elif verb in ("pour", "drain"):
            water &= ~(1 << obj(action[1]))
            tank = tank or verb == "pour"
        elif verb == "make-coffee":
            o = obj(action[1])
            coffee, dirty, tank = coffee | 1 << o, dirty | 1 << o, False
        elif verb == "wash":
            dirty &= ~(1 << obj(action[1]))
        elif verb == "apply-spread":
            sandwich, dirty = True, dirty | 1 << m.KNIFE
        elif verb == "make-fruit-bowl":
            fruit, dirty = True, dirty | 1 << m.KNIFE | 1 << m.BOWL
        else:
            raise InvalidAction(f"unknown action {tuple(action)}")
    return State(tuple(where), robot, held, dirty, water, coffee, tank, sandwich, fruit)


def _ground_actions() -> tuple[Action, ...]:
    con, obs = m.CONTAINERS, m.OBJECTS
    fillable = [obs[o] for o in m.bits(m.FILLABLE)]
    jars = [obs[o] for o in m.bits(m.JARS)]
    out: list[Action] = [
        ("move", m.PLACES[a], con[c])
        for a in range(m.N_PLACES)
        for c in range(m.N_CONTAINERS)
        if c != a
    ]
    for verb in ("pick", "place"):
        out += [(verb, o, c) for o in obs for c in con]
    out += [("fill", o) for o in fillable]
    out += [("refill", o, j, c) for o in fillable for j in jars if j != o for c in con]
    out += [("pour", o) for o in fillable] + [("drain", o) for o in fillable]
    out += [("make-coffee", obs[o]) for o in m.bits(m.DRINKWARE)]
    out += [("wash", obs[o]) for o in m.bits(m.WASHABLE)]
    out += [("apply-spread", "bread", "orangespread", "knife1")]
    out += [("make-fruit-bowl", "apple", "bowl1", "knife1")]
    return tuple(out)


GROUND_ACTIONS: tuple[Action, ...] = _ground_actions()
"""Every ground action of a restaurant problem (the same in every env), in ground order."""


def _applicable(s: State) -> list[Action]:
    """:meth:`Env.applicable_actions`, computed from the state (no trial of every action)."""
    con, obs, here = m.CONTAINERS, m.OBJECTS, s.robot
    out: list[Action] = [
        ("move", m.PLACES[here], con[c]) for c in range(m.N_CONTAINERS) if c != here
    ]
    if here == m.START:
        return out
    o = s.held
    if o == -1:
        out += [("pick", obs[x], con[here]) for x, c in enumerate(s.where) if c == here]
    else:
        out.append(("place", obs[o], con[here]))
    ready = o >= 0 and _has(m.FILLABLE, o) and not _has(s.dirty | s.water | s.coffee, o)
    if ready and here == m.FOUNTAIN:
        out.append(("fill", obs[o]))
    if ready:
        out += [
            ("refill", obs[o], obs[j], con[here])
            for j in m.bits(m.JARS)
            if j != o and s.where[j] == here and _has(s.water, j)
        ]
    wet = o >= 0 and _has(s.water, o)
    if wet and here == m.COFFEE_MACHINE:
        out.append(("pour", obs[o]))
    if wet and here == m.FOUNTAIN:
        out.append(("drain", obs[o]))
    if here == m.COFFEE_MACHINE and s.machine_water and s.where[m.GRINDS] == here:
        busy = s.dirty | s.water | s.coffee
        out += [
            ("make-coffee", obs[x])
            for x in m.bits(m.DRINKWARE)
            if s.where[x] == here and not _has(busy, x)
        ]
    if here == m.DISHWASHER:
        out += [("wash", obs[x]) for x in m.bits(s.dirty) if s.where[x] == here]
    out += _recipes(s)
    return out


def _recipes(s: State) -> list[Action]:
    """The applicable apply-spread and make-fruit-bowl (knife in hand at the countertop)."""
    if s.robot != m.COUNTERTOP or s.held != m.KNIFE or _has(s.dirty, m.KNIFE):
        return []
    out: list[Action] = []
    top = m.COUNTERTOP
    if not s.sandwich and s.where[m.BREAD] == top and s.where[m.SPREAD] == top:
        out.append(("apply-spread", "bread", "orangespread", "knife1"))
    if s.where[m.APPLE] == top and s.where[m.BOWL] == top and not _has(s.dirty, m.BOWL):
        out.append(("make-fruit-bowl", "apple", "bowl1", "knife1"))
    return out
