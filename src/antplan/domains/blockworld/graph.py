"""Blockworld state -> graph, the GNN's input (paper section V-A; schema in docs/learning.md).

Nodes, in this order: the environment (1), each region (R), each location (L), each block (K)
and, with ``robot=True``, the robot (1). Edges are containment relations, each present in BOTH
directions so that messages flow both ways: environment<->region, region<->location (the
*static* edges, the same for every state of an environment), location<->block and, with the
robot node, robot<->its place (the *dynamic* edges). The robot's place is a location node, or
the environment node while it stands at its start.

Node features (``N_FEATURES = 11`` columns, ``float32``):

* ``0:5``  one-hot entity type ``[environment, region, location, block, robot]``;
* ``5:9``  RGBA colour: region and block colours from ``config.RGBA``; a location takes its
  region's colour; the environment and the robot are zeros;
* ``9:11`` 2D coordinates divided by the world size: region = its rectangle's centre, location =
  its slot, block = its location, robot = its place (start or location), environment = (0.5, 0.5).

A held block (``state.blocks[i] == -1``) takes the robot's place coordinates and has no
location edge; with the robot node it is linked to the robot instead. Changing any of this
changes :data:`FEATURE_SCHEMA_VERSION`, which checkpoints and graph caches record.

:func:`state_graph` is the obvious one-state construction (the oracle); :func:`state_graphs`
builds many states of one environment at once, vectorised, as a shared static part plus dense
per-state arrays, which is what the data set builder and the fast estimator use.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from antplan.domains.blockworld.config import RGBA
from antplan.domains.blockworld.world import Env, State

FEATURE_SCHEMA_VERSION = 1
"""Version of the node/edge layout above; bump on any change."""

NODE_TYPES = ("environment", "region", "location", "block", "robot")
N_FEATURES = len(NODE_TYPES) + 4 + 2
ENV_T, REGION_T, LOCATION_T, BLOCK_T, ROBOT_T = range(5)
_COLOUR, _XY = slice(5, 9), slice(9, 11)


@dataclass(frozen=True)
class StateGraphs:
    """Graphs of ``B`` states of one environment, all with the same ``N`` nodes.

    ``x[b]`` are the node features of state ``b``; edges ``(src, dst)`` are ``static_edges``
    (shared) followed by ``dynamic_edges[b]``. Dynamic edge slots that a state does not use (a
    held block) hold ``pad = N`` in both rows, a dummy node that consumers drop.
    """

    x: np.ndarray
    """``(B, N, F)`` float32 node features."""
    static_edges: np.ndarray
    """``(2, Es)`` int64 edges shared by every state (environment/region/location)."""
    dynamic_edges: np.ndarray
    """``(B, 2, Ed)`` int64 per-state edges (location<->block, robot<->place), padded with ``N``."""

    @property
    def n_nodes(self) -> int:
        return self.x.shape[1]

    def graph(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """State ``b`` as ``(x (N, F), edge_index (2, E))`` with the padding dropped."""
        dyn = self.dynamic_edges[b]
        dyn = dyn[:, dyn[0] < self.n_nodes]
        return self.x[b], np.concatenate([self.static_edges, dyn], axis=1)


@dataclass(frozen=True)
class _Layout:
    """Per-environment constants of the graph."""

    n_nodes: int
    first_location: int
    first_block: int
    robot_node: int  # -1 without a robot node
    x_static: np.ndarray  # (N, F) with block/robot coordinates zero
    place_xy: np.ndarray  # (L + 1, 2) normalised coordinates of every place (start last)
    static_edges: np.ndarray


def _layout(env: Env, robot: bool) -> _Layout:
    key = ("graph-layout", FEATURE_SCHEMA_VERSION, robot)
    cached = env.memo.get(key)
    if cached is not None:
        return cached
    size = float(env.config.size)
    n_r, n_l, n_b = len(env.regions), len(env.locations), len(env.blocks)
    first_location, first_block = 1 + n_r, 1 + n_r + n_l
    n = first_block + n_b + (1 if robot else 0)
    x = np.zeros((n, N_FEATURES), dtype=np.float32)
    x[0, ENV_T] = 1.0
    x[0, _XY] = 0.5
    for i, reg in enumerate(env.regions):
        x0, y0, x1, y1 = reg.rect
        x[1 + i, REGION_T] = 1.0
        x[1 + i, _COLOUR] = RGBA[reg.colour]
        x[1 + i, _XY] = ((x0 + x1) / 2 / size, (y0 + y1) / 2 / size)
    for i, loc in enumerate(env.locations):
        x[first_location + i, LOCATION_T] = 1.0
        x[first_location + i, _COLOUR] = RGBA[env.regions[loc.region].colour]
        x[first_location + i, _XY] = (loc.xy[0] / size, loc.xy[1] / size)
    for i, blk in enumerate(env.blocks):
        x[first_block + i, BLOCK_T] = 1.0
        x[first_block + i, _COLOUR] = RGBA[blk.colour]
    if robot:
        x[n - 1, ROBOT_T] = 1.0
    place_xy = np.array([loc.xy for loc in env.locations] + [env.start], dtype=np.float64) / size
    src, dst = [], []
    for i, reg in enumerate(env.regions):
        src += [0, 1 + i]
        dst += [1 + i, 0]
        for li in reg.locations:
            src += [1 + i, first_location + li]
            dst += [first_location + li, 1 + i]
    layout = _Layout(
        n_nodes=n,
        first_location=first_location,
        first_block=first_block,
        robot_node=n - 1 if robot else -1,
        x_static=x,
        place_xy=place_xy.astype(np.float32),
        static_edges=np.array([src, dst], dtype=np.int64),
    )
    env.memo[key] = layout
    return layout


try:  # the common case (hand empty, no robot node) in one native call: the same arrays
    from antplan._native import state_graphs_rows as _native_graphs
except ImportError:  # pragma: no cover - exercised only without a build
    _native_graphs = None


def n_nodes(env: Env, robot: bool = False) -> int:
    """Number of nodes of every state graph of ``env``."""
    return _layout(env, robot).n_nodes


def state_graph(env: Env, state: State, robot: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """One state as ``(x (N, F) float32, edge_index (2, E) int64)``; plain loops (the oracle)."""
    size = float(env.config.size)
    nr, nl = len(env.regions), len(env.locations)
    fl, fb = 1 + nr, 1 + nr + nl
    n = fb + len(env.blocks) + (1 if robot else 0)
    x = np.zeros((n, N_FEATURES), dtype=np.float32)
    edges: list[tuple[int, int]] = []

    def link(a: int, b: int) -> None:
        edges.extend([(a, b), (b, a)])

    x[0, ENV_T], x[0, 9], x[0, 10] = 1.0, 0.5, 0.5
    for i, reg in enumerate(env.regions):
        x[1 + i, REGION_T] = 1.0
        x[1 + i, 5:9] = RGBA[reg.colour]
        x[1 + i, 9] = (reg.rect[0] + reg.rect[2]) / 2 / size
        x[1 + i, 10] = (reg.rect[1] + reg.rect[3]) / 2 / size
        link(0, 1 + i)
        for li in reg.locations:
            link(1 + i, fl + li)
    for li, loc in enumerate(env.locations):
        x[fl + li, LOCATION_T] = 1.0
        x[fl + li, 5:9] = RGBA[env.regions[loc.region].colour]
        x[fl + li, 9], x[fl + li, 10] = loc.xy[0] / size, loc.xy[1] / size
    robot_xy = env.start if state.robot == env.start_place else env.locations[state.robot].xy
    for bi, blk in enumerate(env.blocks):
        x[fb + bi, BLOCK_T] = 1.0
        x[fb + bi, 5:9] = RGBA[blk.colour]
        loc = state.blocks[bi]
        xy = env.locations[loc].xy if loc >= 0 else robot_xy
        x[fb + bi, 9], x[fb + bi, 10] = xy[0] / size, xy[1] / size
        if loc >= 0:
            link(fl + loc, fb + bi)
        elif robot:
            link(n - 1, fb + bi)
    if robot:
        x[n - 1, ROBOT_T] = 1.0
        x[n - 1, 9], x[n - 1, 10] = robot_xy[0] / size, robot_xy[1] / size
        link(n - 1, 0 if state.robot == env.start_place else fl + state.robot)
    return x, np.array(edges, dtype=np.int64).T.reshape(2, -1)


def single_state_graph(
    env: Env, state: State, robot: bool = False
) -> tuple[np.ndarray, np.ndarray, int]:
    """One state as :func:`state_graphs` builds it, without the batch machinery (the Gymnasium
    env's per-step observation): ``(x (N, F) float32, links (E, 2) int64, n_static)``, the
    static edges first, then the state's own in :func:`state_graphs`' order, padding dropped."""
    lay = _layout(env, robot)
    fl, fb, here = lay.first_location, lay.first_block, state.robot
    blocks = state.blocks
    x = lay.x_static.copy()
    n_static, k = lay.static_edges.shape[1], len(blocks)
    if state.held < 0 and not robot and k:  # the usual case, in whole-array steps
        locs = np.array(blocks)
        x[fb : fb + k, 9:11] = lay.place_xy[locs]
        links = np.empty((n_static + 2 * k, 2), dtype=np.int64)
        links[:n_static] = lay.static_edges.T
        locs += fl
        nodes = np.arange(fb, fb + k)
        links[n_static : n_static + k, 0] = links[n_static + k :, 1] = locs
        links[n_static : n_static + k, 1] = links[n_static + k :, 0] = nodes
        return x, links, n_static
    x[fb : fb + len(blocks), 9:11] = lay.place_xy[[loc if loc >= 0 else here for loc in blocks]]
    dyn = [(fl + loc, fb + b) for b, loc in enumerate(blocks) if loc >= 0]
    dyn += [(j, i) for i, j in dyn]
    if robot:
        rn = lay.robot_node
        x[rn, 9:11] = lay.place_xy[here]
        place = 0 if here == env.start_place else fl + here
        held = [(rn, fb + b) for b, loc in enumerate(blocks) if loc < 0]
        dyn += [(rn, place), (place, rn), *held, *[(j, i) for i, j in held]]
    links = np.empty((n_static + len(dyn), 2), dtype=np.int64)
    links[:n_static] = lay.static_edges.T
    if dyn:
        links[n_static:] = dyn
    return x, links, n_static


def _block_robot_arrays(states: Sequence[State]) -> tuple[np.ndarray, np.ndarray]:
    """``(blocks (B, K), robot (B,))`` int64 arrays of a sequence of states (hand-empty or not)."""
    blocks = np.array([s.blocks for s in states], dtype=np.int64)
    robot = np.array([s.robot for s in states], dtype=np.int64)
    return blocks.reshape(len(states), -1), robot


def state_graphs(
    env: Env,
    states: Sequence[State] | None = None,
    robot: bool = False,
    *,
    blocks: np.ndarray | None = None,
    robots: np.ndarray | None = None,
) -> StateGraphs:
    """Graphs of many states of ``env`` at once (vectorised; equal to :func:`state_graph`).

    Give ``states`` or the arrays ``blocks`` (B, K) of location indices (-1 = held) and
    ``robots`` (B,) of place indices, e.g. straight from a data shard.
    """
    lay = _layout(env, robot)
    if states is not None:
        blocks, robots = _block_robot_arrays(states)
    blocks = np.asarray(blocks, dtype=np.int64)
    robots = np.asarray(robots, dtype=np.int64)
    if not robot and blocks.size and blocks.min() >= 0 and _native_graphs is not None:
        x, dyn = _native_graphs(
            lay.x_static, lay.place_xy, lay.first_location, lay.first_block, _XY.start,
            np.ascontiguousarray(blocks, dtype=np.int32),
        )  # fmt: skip
        return StateGraphs(x=x, static_edges=lay.static_edges, dynamic_edges=dyn)
    n_states, n_blocks = blocks.shape
    x = np.broadcast_to(lay.x_static, (n_states, *lay.x_static.shape)).copy()
    held = blocks < 0
    robot_xy = lay.place_xy[robots]  # (B, 2)
    block_xy = lay.place_xy[np.where(held, 0, blocks)]  # (B, K, 2)
    block_xy[held] = np.broadcast_to(robot_xy[:, None, :], block_xy.shape)[held]
    bslice = slice(lay.first_block, lay.first_block + n_blocks)
    x[:, bslice, 9:11] = block_xy
    block_nodes = np.broadcast_to(np.arange(n_blocks) + lay.first_block, (n_states, n_blocks))
    pad = lay.n_nodes
    loc_nodes = np.where(held, pad, blocks + lay.first_location)
    blk_nodes = np.where(held, pad, block_nodes)
    src = [loc_nodes, blk_nodes]
    dst = [blk_nodes, loc_nodes]
    if robot:
        rn = lay.robot_node
        x[:, rn, 9:11] = robot_xy
        place_node = np.where(robots == env.start_place, 0, robots + lay.first_location)
        rcol = np.full((n_states, 1), rn)
        held_src = np.where(held, rn, pad)  # robot -> held block
        held_dst = np.where(held, block_nodes, pad)
        src += [rcol, place_node[:, None], held_src, held_dst]
        dst += [place_node[:, None], rcol, held_dst, held_src]
    s = np.concatenate(src, axis=1)
    d = np.concatenate(dst, axis=1)
    dyn = np.stack([s, d], axis=1)
    return StateGraphs(x=x, static_edges=lay.static_edges, dynamic_edges=dyn)
