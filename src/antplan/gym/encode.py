"""Observation pieces of the Gymnasium envs: state graphs, task tokens and candidate states.

All of them are domain-neutral: the graph comes from the domain's
:class:`~antplan.core.domain.GraphEncoder` (the GNN's nodes and features), a task is encoded
from the atoms of its goal, and candidate states from the env's shard columns
(:meth:`~antplan.core.domain.Env.encode_states`).
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from gymnasium.spaces import GraphInstance

from antplan.core.domain import Column, Env, GraphEncoder, State, Task
from antplan.core.errors import AntplanError

VOCABULARY = 4096
"""Task tokens are ``1 + crc32(symbol) % (VOCABULARY - 1)``; 0 pads."""
STATIC, DYNAMIC = 0, 1
"""Edge features: an edge shared by every state of the world, or one of this state's."""


def token(symbol: str) -> int:
    """The task token of a predicate or object name (case-insensitive, stable across runs)."""
    return 1 + zlib.crc32(symbol.lower().encode()) % (VOCABULARY - 1)


def task_tokens(task: Task, max_atoms: int, max_arity: int) -> np.ndarray:
    """``(max_atoms, 1 + max_arity)`` int64: one row per goal atom, ``[predicate, args...]``
    tokens, zero-padded. Atoms beyond ``max_atoms`` or arguments beyond ``max_arity`` are
    dropped (the env checks its tasks fit)."""
    out = np.zeros((max_atoms, 1 + max_arity), dtype=np.int64)
    for i, atom in enumerate(task.goal().atoms[:max_atoms]):
        out[i, : len(atom)] = [token(s) for s in atom[: 1 + max_arity]]
    return out


def graph_space(n_features: int) -> spaces.Graph:
    """Node features as the GNN sees them; one edge feature, :data:`STATIC` or :data:`DYNAMIC`."""
    node = spaces.Box(-np.inf, np.inf, shape=(n_features,), dtype=np.float32)
    return spaces.Graph(node_space=node, edge_space=spaces.Discrete(2))


@dataclass(frozen=True)
class GraphStatic:
    """Per-world constants of the state graph: the static edge links and their features."""

    links: np.ndarray
    kinds: np.ndarray
    n_nodes: int


def state_graph(
    encoder: GraphEncoder, env: Env, state: State, robot: bool, static: GraphStatic | None
) -> tuple[GraphInstance, GraphStatic | None]:
    """``state`` as a :class:`GraphInstance` (static edges first, then the state's own), and
    the world's :class:`GraphStatic` to pass next time. Uses the encoder's optional one-state
    fast path ``single_state_graph(env, state, robot) -> (x, links, n_static)`` when it has
    one, else :func:`batch_state_graph` (the same arrays; tests/gym compare the two)."""
    fast = getattr(encoder, "single_state_graph", None)
    if fast is None:
        return batch_state_graph(encoder, env, state, robot, static)
    x, links, n_static = fast(env, state, robot)
    key = (n_static, len(links))
    kinds = _KINDS.get(key)
    if kinds is None:
        if len(_KINDS) > 4096:
            _KINDS.clear()
        kinds = _KINDS[key] = np.zeros(len(links), dtype=np.int64)
        kinds[n_static:] = DYNAMIC
    return GraphInstance(x, kinds.copy(), links), static


_KINDS: dict[tuple[int, int], np.ndarray] = {}
"""Edge-feature templates by (static edges, all edges)."""


def batch_state_graph(
    encoder: GraphEncoder, env: Env, state: State, robot: bool, static: GraphStatic | None
) -> tuple[GraphInstance, GraphStatic]:
    """:func:`state_graph` through the encoder's batch path ``state_graphs`` (any domain)."""
    batch = encoder.state_graphs(env, [state], robot)
    if static is None:
        links = np.ascontiguousarray(batch.static_edges.T)
        static = GraphStatic(links, np.full(len(links), STATIC, np.int64), batch.n_nodes)
    dyn = batch.dynamic_edges[0]
    dyn = dyn[:, dyn[0] < static.n_nodes].T
    links = np.concatenate([static.links, dyn])
    kinds = np.concatenate([static.kinds, np.full(len(dyn), DYNAMIC, np.int64)])
    return GraphInstance(batch.x[0], kinds, links), static


def candidate_space(columns: Sequence[Column], n: int, width: int) -> spaces.Dict:
    """One ``(n, width)`` int16 array per shard column of the domain's states (a column of
    width ``w`` fills the first ``w`` entries of a row; the rest stay 0)."""
    return spaces.Dict(
        {c.name: spaces.Box(-32768, 32767, shape=(n, width), dtype=np.int16) for c in columns}
    )


def candidate_arrays(
    env: Env, columns: Sequence[Column], states: Sequence[State], n: int, width: int
) -> dict[str, np.ndarray]:
    """The first ``n`` of ``states`` as :func:`candidate_space` arrays (zero rows beyond)."""
    states = list(states[:n])
    if not states:
        return {c.name: np.zeros((n, width), dtype=np.int16) for c in columns}
    return pad_columns(env, columns, env.encode_states(states), n, width)


def pad_columns(
    env: Env, columns: Sequence[Column], enc: dict[str, np.ndarray], n: int, width: int
) -> dict[str, np.ndarray]:
    """Encoded states (``env.encode_states``' columns, at most ``n`` rows) as
    :func:`candidate_space` arrays, zero-padded to ``(n, width)``."""
    out = {}
    planes = np.zeros((len(columns), n, width), dtype=np.int16)  # one allocation, a view each
    for c, arr in zip(columns, planes, strict=True):
        col = enc[c.name]
        if col.ndim == 1:
            arr[: len(col), 0] = col
        else:
            if col.shape[1] > width:
                raise AntplanError(
                    f"environment {env.seed}: state column '{c.name}' has {col.shape[1]} "
                    f"entries, more than option 'max_state_width' ({width})"
                )
            arr[: len(col), : col.shape[1]] = col
        out[c.name] = arr
    return out
