"""The :class:`Domain` protocol: what a world supplies so that every stage can run on it.

A domain has two halves. The :class:`Domain` object (one per domain, found by name through
:func:`antplan.domains.get_domain`) makes environments and knows the things that do not belong
to one environment: its world configuration, task syntax, planners, graph encoding and pictures.
An :class:`Env` (one generated world) carries everything that needs the world's data: the task
distribution, the simulator, PDDL, exact-state goals, Alg. 1 candidates, waypoints for
preparation and the shard encoding of its states.

States and tasks are opaque to the core: a state is any hashable value an env accepts, a task is
anything with ``goal() -> Goal`` and ``str()`` (its compact, parseable form). The blockworld
package under ``domains`` is the first implementation; ``tests/contract/`` runs every
registered domain through this protocol.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from antplan.core.types import Action, Goal, PlanningEnv

State = Hashable
"""A state of some domain: hashable, compared by value."""


@runtime_checkable
class Task(Protocol):
    """A task of some domain: hashable, ``str(task)`` is its compact form."""

    def goal(self) -> Goal:
        """The PDDL-level goal the task asks for."""

    def to_json(self) -> dict:
        """The task as a versioned JSON document (:meth:`Domain.task_from_json` inverts it)."""


@dataclass(frozen=True)
class Waypoint:
    """A state along a plan where preparation may stop: reached after ``n_actions`` actions
    that cost ``cost`` in all."""

    state: State
    cost: int
    n_actions: int


@dataclass(frozen=True)
class Panel:
    """One scene of a picture of several: a state, an optional plan from it, a title."""

    state: State
    actions: Sequence[Action] = ()
    title: str = ""


@dataclass(frozen=True)
class Column:
    """One shard column of a domain's states: ``kind`` is ``int16`` (a scalar per state) or
    ``list<int16>`` (a fixed number of entries per state, ``width`` of them)."""

    name: str
    kind: str
    width: int = 1


@runtime_checkable
class Env(PlanningEnv, Protocol):
    """One generated world of a domain (immutable after generation).

    Optional methods (not protocol members, so an env without them still conforms; callers
    look them up with ``getattr`` and say in one line when a choice needs one):

    * ``relocate(state, rng) -> State``: simulated annealing's proposal
      (``prepare(method="anneal")``): one random movable thing moved to a random other place,
      always a valid state (``check_state`` passes) that a plan can reach from ``state``;
      ``state`` itself when nothing can move. Draws only from ``rng``.
    * ``stepping_stones(start, target, size) -> list[State]``: states from ``start`` to
      ``target`` (last) whose exact goals preparation plans to in turn when one plan for the
      whole change is too hard (restaurant: ``size`` relocated objects per leg).
    * ``sequence_tasks(rng, n) -> int64 (n,) | None``: the domain's own task mix of an
      evaluation sequence, indices into ``tasks`` (``draw_sequence(mix="family")``; None: the
      domain has none).
    """

    domain: str
    """The registered name of the domain the env belongs to."""
    seed: int
    initial_state: State
    tasks: tuple[tuple[Task, float], ...]
    """The task distribution: ``((task, P(task)), ...)``, probabilities summing to one."""

    # -- JSON ------------------------------------------------------------------------------
    def to_json(self) -> dict:
        """The env as a versioned JSON document (``antplan.<domain>.env``)."""

    def state_to_json(self, state: State) -> dict:
        """A state as a versioned JSON document."""

    def state_from_json(self, data: dict) -> State:
        """Inverse of :meth:`state_to_json`, checked; errors name the field."""

    def check_state(self, state: State) -> None:
        """Raise ``AntplanError`` unless ``state`` is a valid state of this env."""

    def check_task(self, task: Task) -> None:
        """Raise ``AntplanError`` for unknown names or a task no state can satisfy."""

    def describe(self) -> str:
        """A one-line summary for the command line."""

    def describe_task(self, task: Task) -> str:
        """What ``task`` asks for, in words (``antplan tasks``)."""

    def robot_place(self, state: State) -> str:
        """The name of the place where the robot stands in ``state``."""

    # -- states ----------------------------------------------------------------------------
    def random_state(self, rng: np.random.Generator) -> State:
        """A random start state of a task sequence (the evaluation's starts)."""

    def sample_states(self, n: int) -> list[State]:
        """``n`` states to label (datagen); state ``i`` depends on ``(seed, i)`` only."""

    def settle(self, state: State) -> State:
        """The state the next task starts from when a task ended in ``state``: what happens
        between tasks (restaurant: customers consume what was served; blockworld: nothing)."""

    # -- goals and candidates --------------------------------------------------------------
    def state_goal(self, state: State) -> Goal:
        """The goal of reaching exactly ``state`` (what the domain calls exact)."""

    def alternate_goal_states(
        self,
        state: State,
        task: Task,
        plan: Sequence[Action],
        end: State,
        limit: int,
        generator: str = "alg1",
    ) -> list[State]:
        """Alg. 1's G_tau: ``end`` (the plan's own end state) first, then up to ``limit - 1``
        other states that satisfy ``task`` and differ only in what ``plan`` manipulated.

        ``generator`` (optional; callers pass it only when it is not ``alg1``) widens the set
        with a generator of the domain's ``candidate_generators`` (docs/domains.md): Alg. 1's
        candidates first, then its own, all satisfying ``task``, distinct as exact goals."""

    def waypoints(self, state: State, plan: Sequence[Action]) -> list[Waypoint]:
        """The states along ``plan`` from ``state`` where preparation may stop."""

    # -- ground actions (the Gymnasium interface's primitive mode) ------------------------
    def ground_actions(self) -> tuple[Action, ...]:
        """Every ground action of the env's PDDL problem, in a fixed order."""

    def applicable_actions(self, state: State) -> list[Action]:
        """The ground actions whose preconditions hold in ``state``, in ground order."""

    # -- shards ----------------------------------------------------------------------------
    def state_columns(self) -> tuple[Column, ...]:
        """The shard columns that hold a state of this env."""

    def encode_states(self, states: Sequence[State]) -> dict[str, np.ndarray]:
        """States as arrays, one per :meth:`state_columns` entry (``(N,)`` or ``(N, width)``)."""

    def decode_states(self, columns: Mapping[str, np.ndarray]) -> list[State]:
        """Inverse of :meth:`encode_states`, every state checked."""


@dataclass(frozen=True)
class PlannerSpec:
    """A planner backend a domain offers: ``module.cls(**options)`` builds it."""

    module: str
    cls: str
    description: str


@runtime_checkable
class GraphBatch(Protocol):
    """Graphs of ``B`` states of one env, all with the same ``n_nodes`` nodes.

    State ``b`` has node features ``x[b]`` and edges ``static_edges`` (shared by every state of
    the env) followed by ``dynamic_edges[b]``. Dynamic edge slots a state does not use hold
    ``n_nodes`` in both rows (a dummy node): consumers drop them, or point them at a zero row.

    Optional (not a protocol member, so batches without it still conform): ``edge_attr``, a
    ``(B, E_s + E_d, D)`` float32 array of per-edge features aligned with ``static_edges``
    followed by ``dynamic_edges[b]`` (padded slots: any value, dropped with their edge).
    Consumers read it with ``getattr(batch, "edge_attr", None)``; the learning code feeds it to
    models trained with ``--edge-features`` (docs/learning.md). Its layout is part of the
    encoder's ``feature_schema_version``.
    """

    x: np.ndarray
    """``(B, n_nodes, F)`` float32 node features."""
    static_edges: np.ndarray
    """``(2, E_s)`` int64 ``(src, dst)`` edges shared by every state."""
    dynamic_edges: np.ndarray
    """``(B, 2, E_d)`` int64 per-state edges, padded with ``n_nodes``."""

    @property
    def n_nodes(self) -> int:
        """Nodes of every graph of the batch."""

    def graph(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """State ``b`` as ``(x (n_nodes, F), edge_index (2, E))``, padding dropped."""


@runtime_checkable
class GraphEncoder(Protocol):
    """The state -> graph function of a domain (paper V-C), one state or many at once.

    Callers (the data set builder, the estimator) pass the env's own decoded states, e.g.
    ``EnvLabels.states`` of a shard, never shard columns: an encoder that works on arrays
    derives them from the states itself (the blockworld's vectorised builder does; that is a
    few percent of reading the shards).
    ``feature_schema_version`` names the node/edge layout: graph caches and checkpoints record
    it, and a change must bump it. ``robot`` asks for a robot node where the domain has one.
    """

    feature_schema_version: int
    n_features: int
    """``F``, the node feature columns."""

    def state_graph(
        self, env: Env, state: State, robot: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """One state's ``(x (n_nodes, F) float32, edge_index (2, E) int64)`` (the reference)."""

    def state_graphs(self, env: Env, states: Sequence[State], robot: bool = False) -> GraphBatch:
        """Many states of one env at once, equal graph by graph to :meth:`state_graph`."""


@runtime_checkable
class Domain(Protocol):
    """A registered domain: environment factory, encoders, planners and pictures."""

    name: str
    graph: GraphEncoder
    fd_search: str | None
    """Fast Downward's default search for this domain's problems (None: the paper's
    ``astar(hmax())``)."""

    def default_config(self) -> Any:
        """The built-in world configuration."""

    def config_from_json(self, data: dict) -> Any:
        """A world configuration from JSON, checked; ``config.to_json()`` inverts it."""

    def generate(self, seed: int, config: Any = None) -> Env:
        """The env of ``seed`` under ``config`` (default: :meth:`default_config`)."""

    def env_from_json(self, data: dict) -> Env:
        """Inverse of ``Env.to_json``, checked; errors name the field."""

    def parse_task(self, text: str) -> Task:
        """A task from its compact form (``str(task)``)."""

    def task_from_json(self, data: dict) -> Task:
        """A task from its versioned JSON document."""

    def planners(self) -> Mapping[str, PlannerSpec]:
        """The domain's own planner backends (Fast Downward is always added by the core)."""

    def render_png(
        self, path: Any, env: Env, state: State, actions: Sequence[Action] = (), title: str = ""
    ) -> None:
        """A picture of ``state`` (and ``actions`` from it) written to ``path``."""

    def render_sequence(
        self,
        path: Any,
        env: Env,
        panels: Sequence[Panel],
        title: str | None = None,
        columns: int = 4,
    ) -> None:
        """Panels (state and plan each) in rows of ``columns``, written to ``path``."""
