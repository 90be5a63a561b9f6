"""The blockworld environment (regions, locations, blocks, obstacles, robot) and its states.

An :class:`Env` is immutable after generation. Places the robot can stand at are indexed
``0 .. L-1`` for the locations and ``L`` for the robot's start position; ``move_cost[i, j]`` is the
integer cost of the ``move`` action between places (metric: symmetric, zero diagonal, triangle
inequality exact). A :class:`State` stores indices, so it is small, hashable and fast to compare.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

from antplan.core.domain import Column, Waypoint
from antplan.core.errors import AntplanError
from antplan.core.io import MAX_SEED, Fields
from antplan.core.types import Action, Atom, Goal, InvalidAction
from antplan.domains.blockworld.config import RGBA, WorldConfig
from antplan.domains.blockworld.motion import MAX_MOVE_COST
from antplan.domains.blockworld.tasks import Task

ENV_SCHEMA, ENV_VERSION = "antplan.blockworld.env", 1
STATE_SCHEMA, STATE_VERSION = "antplan.blockworld.state", 1
_STATE_TAG = 0x5747E5
"""Mixed into the seed of :meth:`Env.sample_states` (keeps its stream apart from others)."""
_GOAL_SPECS, _MAX_GOAL_SPECS = "blockworld.goal_specs", 20_000
MAX_LOCATIONS = 60
"""Most locations an environment may have (the native planner's location sets are 64-bit)."""
MAX_COORD = 1e9
"""Largest magnitude of a coordinate in an environment file."""
MAX_SAMPLE_STATES = 100_000
"""Most states :meth:`Env.sample_states` makes at once (each is a Python object and a row of
task costs: a million would take gigabytes)."""
START = "start"
"""Name of the robot's start place (never a location: nothing can be put there)."""

Rect = tuple[float, float, float, float]
"""Axis-aligned rectangle ``(x0, y0, x1, y1)`` with ``x0 < x1`` and ``y0 < y1``."""


@dataclass(frozen=True)
class Region:
    name: str
    colour: str
    rect: Rect
    locations: tuple[int, ...]


@dataclass(frozen=True)
class Location:
    name: str
    region: int
    xy: tuple[float, float]


@dataclass(frozen=True)
class Block:
    name: str
    colour: str


@dataclass(frozen=True)
class GoalSpec:
    """A blockworld goal resolved to indices (:meth:`Env.goal_spec`).

    ``region[b]``: the region block ``b`` must be in (``in-region`` atoms); ``at[b]``: the
    location it must be at (``at`` atoms); ``hand_empty``: whether the hand must be empty;
    ``atoms``: the goal's atoms in order, spelt as the environment spells its names;
    ``conflict``: why no state satisfies the goal, or ``""``.
    """

    region: dict[int, int]
    at: dict[int, int]
    hand_empty: bool
    atoms: tuple[Atom, ...]
    conflict: str = ""


@dataclass(frozen=True, slots=True)
class State:
    """Where every block is, where the robot stands and what it holds.

    ``blocks[i]`` is the location index of block ``i`` (``-1`` while it is held), ``robot`` is a
    place index (``L`` = the start position) and ``held`` the index of the held block or ``-1``.
    """

    blocks: tuple[int, ...]
    robot: int
    held: int = -1


@dataclass(eq=False)
class Env:
    """A generated blockworld: geometry, move costs, initial state and task distribution."""

    seed: int
    config: WorldConfig
    regions: tuple[Region, ...]
    locations: tuple[Location, ...]
    blocks: tuple[Block, ...]
    obstacles: tuple[Rect, ...]
    start: tuple[float, float]
    move_cost: np.ndarray
    initial_state: State
    tasks: tuple[tuple[Task, float], ...] = ()
    """The task distribution: ``((Task, probability), ...)``."""
    memo: dict = field(default_factory=dict, repr=False)
    """Derived data computed once per environment (goal specs, planners' compiled problems),
    keyed by a prefixed name such as ``native.problem``."""
    domain: ClassVar[str] = "blockworld"

    # -- names and indices -------------------------------------------------------------------
    @property
    def n_locations(self) -> int:
        return len(self.locations)

    @property
    def start_place(self) -> int:
        return len(self.locations)

    @cached_property
    def place_names(self) -> tuple[str, ...]:
        return tuple(loc.name for loc in self.locations) + (START,)

    @cached_property
    def _place_index(self) -> dict[str, int]:
        return {n.lower(): i for i, n in enumerate(self.place_names)}

    @cached_property
    def _block_index(self) -> dict[str, int]:
        return {b.name.lower(): i for i, b in enumerate(self.blocks)}

    @cached_property
    def _region_index(self) -> dict[str, int]:
        return {r.name.lower(): i for i, r in enumerate(self.regions)}

    @cached_property
    def location_region(self) -> np.ndarray:
        """Region index of every location."""
        return np.array([loc.region for loc in self.locations], dtype=np.int64)

    def place(self, name: str) -> int:
        try:
            return self._place_index[name.lower()]
        except KeyError:
            raise AntplanError(
                f"unknown place '{name}' (known: {', '.join(self.place_names)})"
            ) from None

    def location(self, name: str) -> int:
        i = self.place(name)
        if i == self.start_place:
            raise AntplanError(f"'{name}' is the robot's start, not a location a block can be at")
        return i

    def block(self, name: str) -> int:
        try:
            return self._block_index[name.lower()]
        except KeyError:
            known = ", ".join(b.name for b in self.blocks)
            raise AntplanError(f"unknown block '{name}' (known: {known})") from None

    def region(self, name: str) -> int:
        try:
            return self._region_index[name.lower()]
        except KeyError:
            known = ", ".join(r.name for r in self.regions)
            raise AntplanError(f"unknown region '{name}' (known: {known})") from None

    # -- PlanningEnv protocol --------------------------------------------------------------
    def pddl_domain(self) -> str:
        from antplan.domains.blockworld.pddl import domain_text

        return domain_text(self.config.pick_place_cost)

    def pddl_problem(self, state: State, goal: Goal) -> str:
        from antplan.domains.blockworld.pddl import problem_text

        return problem_text(self, state, goal)

    def apply(self, state: State, action: Action) -> tuple[State, int]:
        """Apply one ground action (names are case-insensitive); check its preconditions."""
        if not action:
            raise InvalidAction("empty action")
        name, args = action[0].lower(), action[1:]
        try:
            if name == "move" and len(args) == 2:
                a, b = self.place(args[0]), self.place(args[1])
                if state.robot != a:
                    raise InvalidAction(
                        f"robot is at {self.place_names[state.robot]}, not {args[0]}"
                    )
                return State(state.blocks, b, state.held), int(self.move_cost[a, b])
            if name in ("pick", "place") and len(args) == 3:
                b, loc, reg = self.block(args[0]), self.location(args[1]), self.region(args[2])
            else:
                raise InvalidAction(f"unknown action or wrong arity: {action}")
        except InvalidAction:
            raise
        except AntplanError as exc:
            raise InvalidAction(str(exc)) from None
        if self.locations[loc].region != reg:
            raise InvalidAction(f"{args[1]} is not in region {args[2]}")
        if state.robot != loc:
            raise InvalidAction(f"robot is at {self.place_names[state.robot]}, not {args[1]}")
        blocks = list(state.blocks)
        if name == "pick":
            if state.held != -1:
                raise InvalidAction(f"hand is not empty (holds {self.blocks[state.held].name})")
            if blocks[b] != loc:
                raise InvalidAction(f"block {args[0]} is not at {args[1]}")
            blocks[b] = -1
            return State(tuple(blocks), state.robot, b), self.config.pick_place_cost
        if state.held != b:
            raise InvalidAction(f"robot does not hold {args[0]}")
        if loc in state.blocks:
            raise InvalidAction(f"location {args[1]} is occupied")
        blocks[b] = loc
        return State(tuple(blocks), state.robot, -1), self.config.pick_place_cost

    def satisfies(self, state: State, goal: Goal) -> bool:
        """Whether every atom of ``goal`` holds in ``state`` (a goal no state meets: False)."""
        spec = self.goal_spec(goal, check=False)
        if spec.conflict or (spec.hand_empty and state.held != -1):
            return False
        blocks = state.blocks
        for b, r in spec.region.items():
            if blocks[b] < 0 or self.locations[blocks[b]].region != r:
                return False
        return all(blocks[b] == loc for b, loc in spec.at.items())

    # -- goals ------------------------------------------------------------------------------
    def state_goal(self, placement: Mapping[str, str] | State) -> Goal:
        """The exact-goal-state goal: every named block at its given location."""
        if isinstance(placement, State):
            goal = self._exact_goal(placement)
            if goal is not None:
                return goal
            placement = {
                self.blocks[i].name: self.place_names[loc]
                for i, loc in enumerate(placement.blocks)
                if loc >= 0
            }
        seen: dict[int, str] = {}
        atoms = []
        for b, loc in placement.items():
            bi, li = self.block(b), self.location(loc)
            if li in seen:
                raise AntplanError(f"goal puts both {seen[li]} and {b} at {loc}")
            seen[li] = b
            atoms.append(("at", self.blocks[bi].name, self.place_names[li]))
        return Goal(tuple(atoms))

    def _exact_goal(self, state: State) -> Goal | None:
        """:meth:`state_goal` of a state whose placed blocks sit at distinct locations, its
        :class:`GoalSpec` cached as :meth:`goal_spec` would parse it (None: any other state,
        left to the checks of :meth:`state_goal`). The fast path of A.P.'s exact goals."""
        n, names, places = self.n_locations, self.blocks, self.place_names
        at = [
            (names[b].name, places[loc], b, loc) for b, loc in enumerate(state.blocks) if loc >= 0
        ]
        if len({x[3] for x in at}) != len(at) or not all(0 <= x[3] < n for x in at):
            return None
        at.sort()  # the order Goal sorts its atoms in (block names are unique)
        goal = Goal(tuple(("at", name, place) for name, place, _, _ in at))
        cache = self.memo.setdefault(_GOAL_SPECS, {})
        if goal not in cache:
            if len(cache) >= _MAX_GOAL_SPECS:
                cache.clear()
            cache[goal] = GoalSpec({}, {b: loc for _, _, b, loc in at}, False, goal.atoms)
        return goal

    def check_goal(self, goal: Goal) -> None:
        """Raise :class:`AntplanError` if ``goal`` can be satisfied by no state."""
        self.goal_spec(goal)

    def goal_spec(self, goal: Goal, check: bool = True) -> GoalSpec:
        """``goal`` resolved to indices: the one reader of blockworld goal atoms.

        Unknown names and atoms other than ``(in-region B R)``, ``(at B L)`` and
        ``(hand-empty)`` raise :class:`AntplanError`; so does a goal no state can satisfy
        unless ``check=False`` (then :attr:`GoalSpec.conflict` says why). Cached in ``memo``.
        """
        cache = self.memo.setdefault(_GOAL_SPECS, {})
        spec = cache.get(goal)
        if spec is None:
            spec = self._parse_goal(goal)
            if len(cache) >= _MAX_GOAL_SPECS:
                cache.clear()
            cache[goal] = spec
        if check and spec.conflict:
            raise AntplanError(spec.conflict)
        return spec

    def _parse_goal(self, goal: Goal) -> GoalSpec:
        region: dict[int, int] = {}
        at: dict[int, int] = {}
        in_region: list[tuple[int, int]] = []
        loc_of: dict[int, int] = {}
        atoms: list[Atom] = []
        hand_empty, conflict = False, ""
        for atom in goal.atoms:
            pred = atom[0].lower()
            if pred == "in-region" and len(atom) == 3:
                b, r = self.block(atom[1]), self.region(atom[2])
                in_region.append((b, r))
                region[b] = r
                atoms.append((pred, self.blocks[b].name, self.regions[r].name))
            elif pred == "at" and len(atom) == 3:
                b, loc = self.block(atom[1]), self.location(atom[2])
                if at.get(b, loc) != loc:
                    conflict = conflict or f"goal puts block {atom[1]} at two locations"
                elif loc_of.get(loc, b) != b:
                    conflict = conflict or f"goal puts two blocks at {atom[2]}"
                at[b], loc_of[loc] = loc, b
                atoms.append((pred, self.blocks[b].name, self.place_names[loc]))
            elif pred == "hand-empty" and len(atom) == 1:
                hand_empty = True
                atoms.append((pred,))
            else:
                raise AntplanError(f"goal atom {atom} is not a blockworld goal atom")
        conflict = conflict or self._region_conflict(in_region, at)
        return GoalSpec(region, at, hand_empty, tuple(atoms), conflict)

    def _region_conflict(self, in_region: list[tuple[int, int]], at: dict[int, int]) -> str:
        """Why the goal's blocks fit no state: a region over capacity or a block in two."""
        per_region: dict[int, set[int]] = {}
        for b, r in in_region:
            per_region.setdefault(r, set()).add(b)
        for b, loc in at.items():
            per_region.setdefault(self.locations[loc].region, set()).add(b)
        for r, bs in per_region.items():
            cap = len(self.regions[r].locations)
            if len(bs) > cap:
                return (
                    f"goal needs {len(bs)} blocks in region {self.regions[r].name},"
                    f" which holds only {cap}"
                )
        regions_of: dict[int, set[int]] = {}
        for r, bs in per_region.items():
            for b in bs:
                regions_of.setdefault(b, set()).add(r)
        for b in [*at, *regions_of]:
            if len(regions_of[b]) > 1:
                return f"goal puts block {self.blocks[b].name} in two regions"
        return ""

    # -- states -----------------------------------------------------------------------------
    def check_state(self, state: State) -> None:
        """Raise :class:`AntplanError` unless ``state`` is a valid state of this environment."""
        if len(state.blocks) != len(self.blocks):
            raise AntplanError(
                f"state has {len(state.blocks)} blocks, environment has {len(self.blocks)}"
            )
        if not 0 <= state.robot <= self.n_locations:
            raise AntplanError(f"state: robot place {state.robot} out of range")
        held = [i for i, loc in enumerate(state.blocks) if loc == -1]
        if held != ([state.held] if state.held != -1 else []):
            raise AntplanError("state: held block and blocks marked held disagree")
        placed = [loc for loc in state.blocks if loc != -1]
        if any(not 0 <= loc < self.n_locations for loc in placed):
            raise AntplanError("state: block location out of range")
        if len(set(placed)) != len(placed):
            dup = next(loc for loc in placed if placed.count(loc) > 1)
            names = [self.blocks[i].name for i, loc in enumerate(state.blocks) if loc == dup]
            raise AntplanError(
                f"state: blocks {' and '.join(names)} are both at {self.place_names[dup]}"
            )

    def state_to_json(self, state: State) -> dict:
        return {
            "schema": STATE_SCHEMA,
            "version": STATE_VERSION,
            "blocks": {
                b.name: (self.place_names[loc] if loc >= 0 else None)
                for b, loc in zip(self.blocks, state.blocks, strict=True)
            },
            "robot": self.place_names[state.robot],
            "holding": self.blocks[state.held].name if state.held >= 0 else None,
        }

    def state_from_json(self, data: dict) -> State:
        f = Fields(data)
        f.check_schema(STATE_SCHEMA, STATE_VERSION)
        blocks = f.get("blocks", dict)
        if sorted(b.lower() for b in blocks) != sorted(self._block_index):
            raise AntplanError(
                "field 'blocks': must name every block of the environment exactly once"
                f" ({', '.join(b.name for b in self.blocks)})"
            )
        locs = [-2] * len(self.blocks)
        for name, loc in blocks.items():
            if loc is not None and not isinstance(loc, str):
                raise AntplanError(f"field 'blocks.{name}': expected a location name or null")
            try:
                locs[self.block(name)] = -1 if loc is None else self.location(loc)
            except AntplanError as exc:
                raise AntplanError(f"field 'blocks.{name}': {exc}") from None
        try:
            robot = self.place(f.get("robot", str))
        except AntplanError as exc:
            raise AntplanError(f"field 'robot': {exc}") from None
        holding = f.get("holding", (str, type(None)), None)
        held = self.block(holding) if holding is not None else -1
        state = State(tuple(locs), robot, held)
        self.check_state(state)
        return state

    def random_state(self, rng: np.random.Generator, robot: int | None = None) -> State:
        """A uniformly random injective placement of the blocks; the robot at ``robot`` or start."""
        locs = rng.permutation(self.n_locations)[: len(self.blocks)]
        return State(tuple(int(x) for x in locs), self.start_place if robot is None else robot)

    def sample_states(self, n: int) -> list[State]:
        """N random states to label (paper V-B): a uniformly random injective placement of the
        blocks, the hand empty and the robot at the location of a uniformly random block.

        After any task the robot stands where it placed the last block, so states the
        anticipatory cost is evaluated at (end states of tasks) look like this. State ``i`` is
        row ``i`` of an (N, L + 1) uniform matrix from a stream seeded by ``seed`` alone: the
        rank order of its first L entries is a uniform permutation of the locations (the first B
        hold the blocks), the last entry picks the robot's block. So state ``i`` depends on
        ``(seed, i)`` only, not on N, the order of the work or the worker.
        """
        if not 0 <= n <= MAX_SAMPLE_STATES:
            raise AntplanError(
                f"states: expected 0 to {MAX_SAMPLE_STATES:,} per environment, got {n:,}"
            )
        n_loc, n_blocks = self.n_locations, len(self.blocks)
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), _STATE_TAG]))
        u = rng.random((n, n_loc + 1))
        blocks = np.argsort(u[:, :n_loc], axis=1, kind="stable")[:, :n_blocks]
        pick = np.minimum((u[:, n_loc] * n_blocks).astype(np.int64), n_blocks - 1)
        robot = blocks[np.arange(n), pick]
        return [
            State(tuple(row), r, -1) for row, r in zip(blocks.tolist(), robot.tolist(), strict=True)
        ]

    # -- Alg. 1 candidates and preparation waypoints ----------------------------------------
    def alternate_goal_states(
        self,
        state: State,
        task,
        plan: Sequence[Action],
        end: State,
        limit: int,
        generator: str = "alg1",
    ) -> list[State]:
        """G_tau of Alg. 1 (:mod:`antplan.domains.blockworld.goals`), widened by
        ``generator`` (``alg1``, ``wide:K``, ``clear:K``: :mod:`~antplan.domains.blockworld.
        candidates`); at most ``limit`` states, the plan's end state first."""
        from antplan.domains.blockworld.candidates import parse, widen
        from antplan.domains.blockworld.goals import alternate_goal_states, manipulated_blocks

        spec = parse(generator)
        moved = manipulated_blocks(self, plan)
        base = alternate_goal_states(self, state, task, end, moved, limit)
        return widen(self, state, task, base, moved, spec, limit)

    def waypoints(self, state: State, plan: Sequence[Action]) -> list[Waypoint]:
        """The state after every ``place`` along ``plan`` (hand empty), with the cost so far."""
        out, cost = [], 0
        for i, action in enumerate(plan):
            state, c = self.apply(state, tuple(action))
            cost += c
            if action[0].lower() == "place":
                out.append(Waypoint(state, cost, i + 1))
        return out

    def plan_end(self, state: State, plan: Sequence[Action]) -> State:
        """Where a planner's plan ends from ``state``, without checking preconditions (the
        Gymnasium env's fast path; :func:`antplan.planning.simulate.simulate` checks them)."""
        blocks, robot, held = list(state.blocks), state.robot, state.held
        place, block = self._place_index, self._block_index
        for action in plan:
            verb = action[0].lower()
            if verb == "move":
                robot = place[action[2].lower()]
            elif verb == "pick":
                held = block[action[1].lower()]
                blocks[held] = -1
            elif verb == "place":
                blocks[block[action[1].lower()]], held = place[action[2].lower()], -1
            else:
                raise InvalidAction(f"unknown action {tuple(action)}")
        return State(tuple(blocks), robot, held)

    # -- ground actions -----------------------------------------------------------------------
    def ground_actions(self) -> tuple[Action, ...]:
        """Every ``move`` (place to other place), then every ``pick``, then every ``place``
        (block x location, with the location's region)."""
        key = "blockworld.ground_actions"
        if key not in self.memo:
            names, n = self.place_names, len(self.place_names)
            moves = [("move", names[a], names[b]) for a in range(n) for b in range(n) if a != b]
            hands = [
                (verb, blk.name, loc.name, self.regions[loc.region].name)
                for verb in ("pick", "place")
                for blk in self.blocks
                for loc in self.locations
            ]
            self.memo[key] = tuple(moves + hands)
        return self.memo[key]

    def applicable_actions(self, state: State) -> list[Action]:
        """The moves from the robot's place, then the one pick or place it can do there."""
        names, here = self.place_names, state.robot
        out: list[Action] = [("move", names[here], to) for to in names if to != names[here]]
        if here == self.start_place:
            return out
        loc = self.locations[here]
        region = self.regions[loc.region].name
        if state.held == -1 and here in state.blocks:
            out.append(("pick", self.blocks[state.blocks.index(here)].name, loc.name, region))
        elif state.held != -1 and here not in state.blocks:
            out.append(("place", self.blocks[state.held].name, loc.name, region))
        return out

    # -- shard columns ------------------------------------------------------------------------
    def state_columns(self) -> tuple[Column, ...]:
        """``blocks`` (location of every block, -1 while held) and ``robot`` (place index)."""
        return (Column("blocks", "list<int16>", len(self.blocks)), Column("robot", "int16"))

    def encode_states(self, states: Sequence[State]) -> dict[str, np.ndarray]:
        n = len(states)
        blocks = np.array([s.blocks for s in states], dtype=np.int16).reshape(n, len(self.blocks))
        return {"blocks": blocks, "robot": np.array([s.robot for s in states], dtype=np.int16)}

    def decode_states(self, columns: Mapping[str, np.ndarray]) -> list[State]:
        blocks, robot = columns["blocks"], columns["robot"]
        states = []
        for i in range(len(robot)):
            locs = tuple(int(x) for x in blocks[i])
            held = locs.index(-1) if -1 in locs else -1
            state = State(locs, int(robot[i]), held)
            try:
                self.check_state(state)
            except AntplanError as exc:
                raise AntplanError(f"row {i}: {exc}") from None
            states.append(state)
        return states

    def describe(self) -> str:
        """A one-line summary of the environment."""
        n_white = sum(b.colour == "white" for b in self.blocks)
        names = [r.name for r in self.regions]
        return (
            f"environment {self.seed}: {len(self.regions)} regions ({', '.join(names)}),"
            f" {self.n_locations} locations, {len(self.blocks)} blocks ({n_white} white),"
            f" {len(self.obstacles)} obstacles, {len(self.tasks)} tasks"
        )

    def describe_task(self, task: Task) -> str:
        """The task's directives in words: ``A (red) into r1; B (blue) into r2``."""
        colour = {b.name: b.colour for b in self.blocks}
        return "; ".join(f"{b} ({colour.get(b, '?')}) into {r}" for b, r in task.directives)

    def robot_place(self, state: State) -> str:
        return self.place_names[state.robot]

    def settle(self, state: State) -> State:
        """Nothing happens between blockworld tasks."""
        return state

    def relocate(self, state: State, rng: np.random.Generator) -> State:
        """Simulated annealing's proposal: one uniformly random placed block onto a uniformly
        random free location, the robot there (the hand as it was); no move: ``state``."""
        placed = [b for b, loc in enumerate(state.blocks) if loc >= 0]
        used = set(state.blocks)
        free = [loc for loc in range(self.n_locations) if loc not in used]
        if not placed or not free:
            return state
        b = placed[int(rng.integers(len(placed)))]
        loc = free[int(rng.integers(len(free)))]
        blocks = state.blocks[:b] + (loc,) + state.blocks[b + 1 :]
        return State(blocks, loc, state.held)

    # -- serialisation ----------------------------------------------------------------------
    def to_json(self) -> dict:
        return {
            "schema": ENV_SCHEMA,
            "version": ENV_VERSION,
            "seed": self.seed,
            "config": self.config.to_json(),
            "regions": [
                {
                    "name": r.name,
                    "colour": r.colour,
                    "rect": list(r.rect),
                    "locations": [self.locations[i].name for i in r.locations],
                }
                for r in self.regions
            ],
            "locations": [
                {"name": loc.name, "region": self.regions[loc.region].name, "xy": list(loc.xy)}
                for loc in self.locations
            ],
            "blocks": [{"name": b.name, "colour": b.colour} for b in self.blocks],
            "obstacles": [list(o) for o in self.obstacles],
            "start": list(self.start),
            "places": list(self.place_names),
            "move_cost": self.move_cost.tolist(),
            "initial_state": self.state_to_json(self.initial_state),
            "tasks": [{"task": str(t), "probability": p} for t, p in self.tasks],
        }

    @classmethod
    def from_json(cls, data: dict) -> Env:
        """Inverse of :meth:`to_json`, every section checked; errors name the field."""
        f = Fields(data)
        f.check_schema(ENV_SCHEMA, ENV_VERSION)
        config = WorldConfig.from_json(f.get("config", dict))
        regions, locations = _layout_from_json(f)
        blocks = _blocks_from_json(f, len(locations))
        obstacles = tuple(
            _rect(Fields({"rect": o}, f"obstacles[{i}]"), "rect")
            for i, o in enumerate(f.get("obstacles", list))
        )
        places = f.get("places", list)
        if places != [loc.name for loc in locations] + [START]:
            raise AntplanError("field 'places': must list the locations in order, then 'start'")
        seed = f.get("seed", int)
        if not 0 <= seed <= MAX_SEED:
            raise AntplanError(f"field 'seed': expected an integer in [0, 2^63), got {seed}")
        env = cls(
            seed=seed,
            config=config,
            regions=regions,
            locations=locations,
            blocks=blocks,
            obstacles=obstacles,
            start=_xy(f, "start"),
            move_cost=_cost_matrix(f.get("move_cost", list), len(places)),
            initial_state=State((), 0),
        )
        initial = f.get("initial_state", dict)
        try:
            env.initial_state = env.state_from_json(initial)
        except AntplanError as exc:
            raise AntplanError(f"field 'initial_state': {exc}") from None
        env.tasks = _tasks_from_json(env, f.get("tasks", list))
        return env

    def check_task(self, task: Task) -> None:
        """Raise :class:`AntplanError` for unknown names or an unsatisfiable task."""
        self.check_goal(task.goal())

    def rgba(self, colour: str) -> tuple[float, float, float, float]:
        return RGBA[colour]


def _layout_from_json(f: Fields) -> tuple[tuple[Region, ...], tuple[Location, ...]]:
    """The ``regions`` and ``locations`` sections, cross-checked."""
    regions_json = f.get("regions", list)
    locs_json = f.get("locations", list)
    region_names = [Fields(r, f"regions[{i}]").get("name", str) for i, r in enumerate(regions_json)]
    if len(set(region_names)) != len(region_names):
        raise AntplanError("field 'regions': region names must be unique")
    locations = []
    for i, lj in enumerate(locs_json):
        lf = Fields(lj, f"locations[{i}]")
        rname = lf.get("region", str)
        if rname not in region_names:
            raise AntplanError(f"field 'locations[{i}].region': unknown region '{rname}'")
        locations.append(Location(lf.get("name", str), region_names.index(rname), _xy(lf, "xy")))
    if len(locations) > MAX_LOCATIONS:
        raise AntplanError(f"field 'locations': at most {MAX_LOCATIONS}, got {len(locations)}")
    loc_names = [loc.name for loc in locations]
    if len(set(loc_names)) != len(loc_names) or START in loc_names:
        raise AntplanError("field 'locations': names must be unique and not 'start'")
    regions = []
    for i, rj in enumerate(regions_json):
        rf = Fields(rj, f"regions[{i}]")
        colour = _colour(rf, "colour")
        members = []
        for name in rf.get("locations", list):
            if name not in loc_names or locations[loc_names.index(name)].region != i:
                raise AntplanError(f"field 'regions[{i}].locations': bad location '{name}'")
            members.append(loc_names.index(name))
        regions.append(Region(region_names[i], colour, _rect(rf, "rect"), tuple(members)))
    return tuple(regions), tuple(locations)


def _blocks_from_json(f: Fields, n_locations: int) -> tuple[Block, ...]:
    """The ``blocks`` section: unique names, fewer blocks than locations."""
    blocks = []
    for i, bj in enumerate(f.get("blocks", list)):
        bf = Fields(bj, f"blocks[{i}]")
        blocks.append(Block(bf.get("name", str), _colour(bf, "colour")))
    if len({b.name.lower() for b in blocks}) != len(blocks):
        raise AntplanError("field 'blocks': block names must be unique")
    if len(blocks) >= n_locations:
        raise AntplanError("field 'blocks': need fewer blocks than locations")
    return tuple(blocks)


def _tasks_from_json(env: Env, items: list) -> tuple:
    """The ``tasks`` section: ``((Task, probability), ...)``, each task checked against ``env``."""
    tasks = []
    for i, tj in enumerate(items):
        tf = Fields(tj, f"tasks[{i}]")
        try:
            task = Task.parse(tf.get("task", str))
            env.check_task(task)
        except AntplanError as exc:
            raise AntplanError(f"field 'tasks[{i}]': {exc}") from None
        p = tf.get("probability", (int, float))
        if not 0 <= p <= 1:
            raise AntplanError(f"field 'tasks[{i}].probability': expected a value in [0, 1]")
        tasks.append((task, float(p)))
    if tasks and abs(sum(p for _, p in tasks) - 1.0) > 1e-6:
        raise AntplanError("field 'tasks': probabilities must sum to 1")
    return tuple(tasks)


def _coord(x) -> bool:
    """A coordinate: a finite number of magnitude at most :data:`MAX_COORD`."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and abs(x) <= MAX_COORD


def _xy(f: Fields, key: str) -> tuple[float, float]:
    v = f.get(key, list)
    if len(v) != 2 or not all(_coord(x) for x in v):
        raise AntplanError(f"field '{f._name(key)}': expected [x, y], finite, |x|, |y| <= 1e9")
    return (float(v[0]), float(v[1]))


def _rect(f: Fields, key: str) -> Rect:
    v = f.get(key, list)
    ok = len(v) == 4 and all(_coord(x) for x in v)
    if not ok or not (v[0] < v[2] and v[1] < v[3]):
        raise AntplanError(f"field '{f._name(key)}': expected [x0, y0, x1, y1] with x0<x1, y0<y1")
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))


def _colour(f: Fields, key: str) -> str:
    c = f.get(key, str)
    if c not in RGBA:
        raise AntplanError(
            f"field '{f._name(key)}': unknown colour '{c}' (known: {', '.join(RGBA)})"
        )
    return c


def _cost_matrix(rows: list, n: int) -> np.ndarray:
    if len(rows) != n or any(not isinstance(r, list) or len(r) != n for r in rows):
        raise AntplanError(f"field 'move_cost': expected a {n} x {n} matrix")
    if not all(
        isinstance(x, int) and not isinstance(x, bool) and 0 <= x <= MAX_MOVE_COST
        for r in rows
        for x in r
    ):
        raise AntplanError(f"field 'move_cost': entries must be integers in [0, {MAX_MOVE_COST:,}]")
    m = np.array(rows, dtype=np.int64)
    if not (m == m.T).all() or m.diagonal().any():
        raise AntplanError("field 'move_cost': must be symmetric with a zero diagonal")
    for k in range(n):  # one intermediate place at a time: n^2 memory, not n^3
        if (m > m[:, k : k + 1] + m[k : k + 1, :]).any():
            raise AntplanError("field 'move_cost': violates the triangle inequality")
    return m
