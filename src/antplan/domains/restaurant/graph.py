"""Restaurant state -> scene graph, the GNN's input (issue 12; schema in docs/restaurant.md).

Nodes, in this fixed order (``n_nodes`` = 28, or 29 with ``robot=True``):

* ``0`` the restaurant (root);
* ``1, 2`` the rooms, ``layout.rooms`` order (kitchen, serving room);
* ``3 .. 15`` the containers, ``model.CONTAINERS`` order;
* ``16 .. 27`` the objects, ``model.OBJECTS`` order;
* ``28`` the robot (with ``robot=True`` only).

Edges, each present in both directions (``(parent, child)`` then ``(child, parent)``):

* static, the same for every state: root<->room, room<->each of its containers;
* dynamic, one pair per object: its container<->it. A held object hangs from the robot node
  when there is one, else from the robot's place (a container; the start pose's room while the
  robot stands at the start), so every object always has exactly one parent and no dynamic slot
  is ever padded;
* dynamic, with the robot node: robot<->its place (a container node, or the start pose's room).

Node features (:data:`FEATURES`, ``N_FEATURES = 47`` columns, ``float32``, 0/1 unless noted):

* ``0:5`` node kind one-hot ``[root, room, container, object, robot]``;
* ``5:18`` container name one-hot (container nodes);
* ``18:27`` object type one-hot, ``model.OBJECT_TYPES`` (object nodes);
* ``27:37`` static object attributes, ``model.ATTRIBUTES`` order (object nodes);
* ``37:45`` state: ``dirty, water, coffee, held`` (objects), ``machine-water`` (the coffee
  machine's node), ``sandwich`` (bread), ``fruit`` (bowl and apple), ``robot-here`` (the node of
  the robot's place: a container, or the start pose's room); ``robot-here`` makes the robot's
  place part of the graph even without a robot node;
* ``45:47`` position ``(x - x0, y - y0) / s`` with ``(x0, y0)`` the floor plan's lower left
  corner and ``s`` its longer side (aspect kept): rooms at their centre, the root at the plan's
  centre, containers at their access point, objects at their container's access point (a held
  object at the robot's), the robot at its place's access point.

Edge features (:data:`EDGE_FEATURES`, ``N_EDGE_FEATURES = 6`` columns, ``float32``; the
optional ``GraphBatch.edge_attr``, read by models trained with ``--edge-features``), one row per
edge in edge order (static, then dynamic):

* ``0`` distance: the Euclidean distance between the endpoints' positions (columns ``45:47``,
  so in units of the floor plan's longer side; the follow-up's only edge feature, there as
  ``1 - d / 600`` grid cells);
* ``1:5`` edge kind one-hot ``[structure, contains, holds, robot-at]``: root<->room and
  room<->container, container<->object it holds, holder (robot node or robot's place)<->held
  object, robot<->its place;
* ``5`` down: 1 on the parent -> child direction of the pair, 0 on the child -> parent one.

Two states that differ in any fact of :class:`~antplan.domains.restaurant.state.State` have
different graphs. :func:`state_graph` is the plain one-state construction (the reference);
:func:`state_graphs` builds many states at once with numpy, graph by graph equal to it, edges
in the same order. Changing any of this bumps :data:`FEATURE_SCHEMA_VERSION`.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

FEATURE_SCHEMA_VERSION = 1
"""Version of the node/edge layout above; bump on any change."""

NODE_KINDS = ("root", "room", "container", "object", "robot")
ROOT_T, ROOM_T, CONTAINER_T, OBJECT_T, ROBOT_T = range(len(NODE_KINDS))
STATE_FEATURES = (
    "dirty",
    "water",
    "coffee",
    "held",
    "machine-water",
    "sandwich",
    "fruit",
    "robot-here",
)
FEATURES: tuple[str, ...] = (
    tuple(f"kind:{k}" for k in NODE_KINDS)
    + tuple(f"container:{c}" for c in m.CONTAINERS)
    + tuple(f"type:{t}" for t in m.OBJECT_TYPES)
    + tuple(f"attribute:{a}" for a, _ in m.ATTRIBUTES)
    + tuple(f"state:{s}" for s in STATE_FEATURES)
    + ("x", "y")
)
"""Column names of the node features."""
N_FEATURES = len(FEATURES)
_COL = {name: i for i, name in enumerate(FEATURES)}
NAME0 = _COL[f"container:{m.CONTAINERS[0]}"]
TYPE0 = _COL[f"type:{m.OBJECT_TYPES[0]}"]
ATTR0 = _COL[f"attribute:{m.ATTRIBUTES[0][0]}"]
DIRTY, WATER, COFFEE, HELD, MACHINE_WATER, SANDWICH, FRUIT, ROBOT_HERE = (
    _COL[f"state:{s}"] for s in STATE_FEATURES
)
XY = slice(_COL["x"], _COL["y"] + 1)
EDGE_KINDS = ("structure", "contains", "holds", "robot-at")
EDGE_FEATURES: tuple[str, ...] = ("distance", *(f"kind:{k}" for k in EDGE_KINDS), "down")
"""Column names of the edge features."""
N_EDGE_FEATURES = len(EDGE_FEATURES)
STRUCTURE_E, CONTAINS_E, HOLDS_E, ROBOT_AT_E = range(1, 1 + len(EDGE_KINDS))
DOWN_E = N_EDGE_FEATURES - 1

N_ROOMS = 2
FIRST_CONTAINER = 1 + N_ROOMS
FIRST_OBJECT = FIRST_CONTAINER + m.N_CONTAINERS
ROBOT_NODE = FIRST_OBJECT + m.N_OBJECTS
"""The robot's node (present with ``robot=True`` only)."""
COFFEE_MACHINE_NODE = FIRST_CONTAINER + m.COFFEE_MACHINE


def n_nodes(robot: bool = False) -> int:
    """Nodes of every restaurant state graph (the same for every env)."""
    return ROBOT_NODE + (1 if robot else 0)


@dataclass(frozen=True)
class StateGraphs:
    """Graphs of ``B`` states of one env (:class:`~antplan.core.domain.GraphBatch`).

    Dynamic edges: ``2 * 12`` object links (``+ 2`` robot links with the robot node); no slot
    is padded in this domain, but consumers must still accept the protocol's padding.
    """

    x: np.ndarray
    """``(B, N, F)`` float32 node features."""
    static_edges: np.ndarray
    """``(2, 30)`` int64 root<->room and room<->container edges."""
    dynamic_edges: np.ndarray
    """``(B, 2, E_d)`` int64 per-state edges."""
    held: np.ndarray | None = field(default=None, repr=False, compare=False)
    """``(B, 12)`` bool: the objects held (what :attr:`edge_attr` is computed from)."""
    robot: bool = False
    """Whether the graphs have a robot node."""

    @functools.cached_property
    def edge_attr(self) -> np.ndarray:
        """``(B, E_s + E_d, N_EDGE_FEATURES)`` float32 edge features, static then dynamic
        edges (computed on first use: most consumers never read them)."""
        held = self.held if self.held is not None else self.x[:, FIRST_OBJECT:ROBOT_NODE, HELD] > 0
        return _edge_attr(self.x, self.static_edges, self.dynamic_edges, held, self.robot)

    @property
    def n_nodes(self) -> int:
        return self.x.shape[1]

    def graph(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """State ``b`` as ``(x (N, F), edge_index (2, E))``, padding dropped."""
        dyn = self.dynamic_edges[b]
        dyn = dyn[:, dyn[0] < self.n_nodes]
        return self.x[b], np.concatenate([self.static_edges, dyn], axis=1)


# -- per-env constants ---------------------------------------------------------------------------


def _frame(env: Any) -> tuple[float, float, float, float]:
    """``(x0, y0, w, h)``: the floor plan's (the rooms' union) lower left corner and size."""
    rects = np.array([room.rect for room in env.layout.rooms], dtype=np.float64)
    x0, y0 = rects[:, 0].min(), rects[:, 1].min()
    return float(x0), float(y0), float(rects[:, 2].max() - x0), float(rects[:, 3].max() - y0)


def _norm(frame: tuple[float, float, float, float], xy) -> tuple[float, float]:
    """A point of the floor plan in graph coordinates: ``(x - x0, y - y0) / max(w, h)``."""
    x0, y0, w, h = frame
    s = max(w, h)
    return (xy[0] - x0) / s, (xy[1] - y0) / s


def _place_node(env: Any, place: int) -> int:
    """The node of a place: its container, or the start pose's room."""
    return FIRST_CONTAINER + place if place < m.N_CONTAINERS else 1 + env.room_of(place)


@dataclass(frozen=True)
class _Static:
    x: np.ndarray  # (N, F) features of a state with nothing dynamic set
    place_xy: np.ndarray  # (14, 2) float32 normalised access points, start last
    place_node: np.ndarray  # (14,) int64 node of each place
    edges: np.ndarray  # (2, E_s) int64


def _static(env: Any, robot: bool) -> _Static:
    """The env's graph constants (cached in ``env.memo`` when the env has one)."""
    memo = getattr(env, "memo", None)
    key = ("restaurant-graph", FEATURE_SCHEMA_VERSION, robot)
    if isinstance(memo, dict) and key in memo:
        return memo[key]
    x, edges = state_graph(env, State(tuple(range(m.N_OBJECTS)), m.START), robot)
    x[:, DIRTY : ROBOT_HERE + 1] = 0.0  # set per state, as are the positions of what moves
    x[FIRST_OBJECT:, XY] = 0.0
    frame = _frame(env)
    access = [_norm(frame, env.layout.access[p]) for p in range(m.N_PLACES)]
    out = _Static(
        x=x,
        place_xy=np.array(access, dtype=np.float32),
        place_node=np.array([_place_node(env, p) for p in range(m.N_PLACES)], dtype=np.int64),
        edges=edges[:, : 2 * (N_ROOMS + m.N_CONTAINERS)].copy(),
    )
    if isinstance(memo, dict):
        memo[key] = out
    return out


# -- one state (the reference) -------------------------------------------------------------------


def state_graph(env: Any, state: State, robot: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """One state as ``(x (N, F) float32, edge_index (2, E) int64)``; plain loops."""
    n = n_nodes(robot)
    x = np.zeros((n, N_FEATURES), dtype=np.float32)
    x[0, ROOT_T] = 1.0
    frame = x0, y0, w, h = _frame(env)
    x[0, XY] = _norm(frame, (x0 + w / 2, y0 + h / 2))
    static, parent_child = [], []
    for r, room in enumerate(env.layout.rooms):
        rx0, ry0, rx1, ry1 = room.rect
        x[1 + r, ROOM_T] = 1.0
        x[1 + r, XY] = _norm(frame, ((rx0 + rx1) / 2, (ry0 + ry1) / 2))
        static.append((0, 1 + r))
    for c in range(m.N_CONTAINERS):
        node = FIRST_CONTAINER + c
        x[node, CONTAINER_T] = 1.0
        x[node, NAME0 + c] = 1.0
        x[node, XY] = _norm(frame, env.layout.access[c])
        static.append((1 + env.room_of(c), node))
    x[COFFEE_MACHINE_NODE, MACHINE_WATER] = float(state.machine_water)
    here = _place_node(env, state.robot)
    x[here, ROBOT_HERE] = 1.0
    robot_xy = _norm(frame, env.layout.access[state.robot])
    for o, name in enumerate(m.OBJECTS):
        node = FIRST_OBJECT + o
        x[node, OBJECT_T] = 1.0
        x[node, TYPE0 + m.OBJECT_TYPES.index(m.OBJECT_TYPE[name])] = 1.0
        for a, (_, mask) in enumerate(m.ATTRIBUTES):
            x[node, ATTR0 + a] = float(mask >> o & 1)
        for col, mask in ((DIRTY, state.dirty), (WATER, state.water), (COFFEE, state.coffee)):
            x[node, col] = float(mask >> o & 1)
        c = state.where[o]
        x[node, HELD] = float(c < 0)
        x[node, XY] = robot_xy if c < 0 else _norm(frame, env.layout.access[c])
        if c >= 0:
            parent_child.append((FIRST_CONTAINER + c, node))
        else:
            parent_child.append((ROBOT_NODE if robot else here, node))
    x[FIRST_OBJECT + m.BREAD, SANDWICH] = float(state.sandwich)
    x[FIRST_OBJECT + m.BOWL, FRUIT] = x[FIRST_OBJECT + m.APPLE, FRUIT] = float(state.fruit)
    if robot:
        x[ROBOT_NODE, ROBOT_T] = 1.0
        x[ROBOT_NODE, XY] = robot_xy
        parent_child.append((ROBOT_NODE, here))
    pairs = _both_ways(static) + _both_ways(parent_child[: m.N_OBJECTS])
    pairs += _both_ways(parent_child[m.N_OBJECTS :])
    return x, np.array(pairs, dtype=np.int64).T.reshape(2, -1)


def _both_ways(pairs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """``pairs`` then the same pairs reversed (the batch's edge order)."""
    return list(pairs) + [(b, a) for a, b in pairs]


def single_state_graph(env: Any, state: State, robot: bool = False):
    """One state for the Gymnasium env: ``(x (N, F), links (E, 2) int64, n_static)``, the
    static edges first, then the state's own in :func:`state_graphs`' order (a batch of one:
    about 3x faster than :func:`state_graph`)."""
    batch = state_graphs(env, [state], robot)
    x, edges = batch.graph(0)
    return x, np.ascontiguousarray(edges.T), batch.static_edges.shape[1]


# -- many states at once -------------------------------------------------------------------------


def _state_arrays(states: Sequence[State]) -> tuple[np.ndarray, np.ndarray]:
    """``where (B, 12)`` and the scalar facts ``(B, 8)``: robot, held, dirty, water, coffee,
    machine_water, sandwich, fruit."""
    where = np.array([s.where for s in states], dtype=np.int64).reshape(len(states), m.N_OBJECTS)
    facts = np.array(
        [
            (s.robot, s.held, s.dirty, s.water, s.coffee, s.machine_water, s.sandwich, s.fruit)
            for s in states
        ],
        dtype=np.int64,
    ).reshape(len(states), 8)
    return where, facts


def state_graphs(env: Any, states: Sequence[State], robot: bool = False) -> StateGraphs:
    """Many states of one env at once (vectorised), graph by graph equal to :func:`state_graph`."""
    st = _static(env, robot)
    where, facts = _state_arrays(states)
    n_states = len(states)
    robots = facts[:, 0]
    x = np.broadcast_to(st.x, (n_states, *st.x.shape)).copy()
    objs = slice(FIRST_OBJECT, FIRST_OBJECT + m.N_OBJECTS)
    shifts = np.arange(m.N_OBJECTS)
    for col, k in ((DIRTY, 2), (WATER, 3), (COFFEE, 4)):
        x[:, objs, col] = (facts[:, k, None] >> shifts) & 1
    held = where < 0
    x[:, objs, HELD] = held
    x[:, objs, XY] = st.place_xy[np.where(held, robots[:, None], where)]
    x[:, COFFEE_MACHINE_NODE, MACHINE_WATER] = facts[:, 5]
    x[:, FIRST_OBJECT + m.BREAD, SANDWICH] = facts[:, 6]
    x[:, FIRST_OBJECT + m.BOWL, FRUIT] = x[:, FIRST_OBJECT + m.APPLE, FRUIT] = facts[:, 7]
    rows = np.arange(n_states)
    here = st.place_node[robots]
    x[rows, here, ROBOT_HERE] = 1.0
    holder = np.full(n_states, ROBOT_NODE) if robot else here
    parent = np.where(held, holder[:, None], where + FIRST_CONTAINER)
    child = np.broadcast_to(np.arange(FIRST_OBJECT, FIRST_OBJECT + m.N_OBJECTS), parent.shape)
    src, dst = [parent, child], [child, parent]
    if robot:
        x[:, ROBOT_NODE, XY] = st.place_xy[robots]
        rcol = np.full((n_states, 1), ROBOT_NODE)
        src += [rcol, here[:, None]]
        dst += [here[:, None], rcol]
    dyn = np.stack([np.concatenate(src, axis=1), np.concatenate(dst, axis=1)], axis=1)
    dyn = dyn.astype(np.int64)
    return StateGraphs(x=x, static_edges=st.edges, dynamic_edges=dyn, held=held, robot=robot)


def _edge_attr(
    x: np.ndarray, static: np.ndarray, dyn: np.ndarray, held: np.ndarray, robot: bool
) -> np.ndarray:
    """Edge features ``(B, E_s + E_d, 6)`` of the batch (see the module docstring)."""
    n_states, n_static = x.shape[0], static.shape[1]
    src = np.concatenate([np.broadcast_to(static[0], (n_states, n_static)), dyn[:, 0]], axis=1)
    dst = np.concatenate([np.broadcast_to(static[1], (n_states, n_static)), dyn[:, 1]], axis=1)
    rows = np.arange(n_states)[:, None]
    out = np.zeros((n_states, src.shape[1], N_EDGE_FEATURES), dtype=np.float32)
    out[:, :, 0] = np.linalg.norm(x[rows, src, XY] - x[rows, dst, XY], axis=2)
    out[:, :n_static, STRUCTURE_E] = 1.0
    out[:, : n_static // 2, DOWN_E] = 1.0  # static pairs: parent -> child first
    k = m.N_OBJECTS
    for half in (slice(n_static, n_static + k), slice(n_static + k, n_static + 2 * k)):
        out[:, half, CONTAINS_E] = ~held
        out[:, half, HOLDS_E] = held
    out[:, n_static : n_static + k, DOWN_E] = 1.0
    if robot:
        out[:, n_static + 2 * k :, ROBOT_AT_E] = 1.0
        out[:, n_static + 2 * k, DOWN_E] = 1.0  # robot -> its place
    return out


def edge_features(env: Any, state: State, robot: bool = False) -> np.ndarray:
    """One state's edge features ``(E, 6)`` float32 in :func:`state_graph`'s edge order
    (plain loops; the reference of :attr:`StateGraphs.edge_attr`)."""
    x, edges = state_graph(env, state, robot)
    n_static = 2 * (N_ROOMS + m.N_CONTAINERS)
    out = np.zeros((edges.shape[1], N_EDGE_FEATURES), dtype=np.float32)
    for e, (a, b) in enumerate(edges.T):
        out[e, 0] = np.hypot(*(x[a, XY] - x[b, XY]))
        obj = a if FIRST_OBJECT <= a < ROBOT_NODE else b if FIRST_OBJECT <= b < ROBOT_NODE else -1
        if e < n_static:
            kind, down = STRUCTURE_E, e < n_static // 2
        elif obj < 0:  # robot <-> its place
            kind, down = ROBOT_AT_E, a == ROBOT_NODE
        else:
            kind = HOLDS_E if state.where[obj - FIRST_OBJECT] < 0 else CONTAINS_E
            down = b == obj
        out[e, kind], out[e, DOWN_E] = 1.0, float(down)
    return out
