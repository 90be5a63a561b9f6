"""Labelled state graphs of a data set folder, built once and cached (paper section V-B/V-C).

:class:`GraphSet` holds every graph of a data set as a few flat tensors (node features, edges
with per-graph node indices, CSR-style pointers, labels). ``gs[i]`` is a PyTorch Geometric
``Data``, so the set works wherever a list of ``Data`` does; :meth:`GraphSet.epoch` lays a whole
epoch out batch after batch so that a training step only slices contiguous ranges (no per-step
collate). Graphs come from the vectorised ``state_graphs`` of the data set's domain (its
:class:`~antplan.core.domain.GraphEncoder`, found through the registry); one data set holds one
domain.

The cache file ``<cache_dir>/graphs-<fingerprint>.pt`` (default ``cache_dir = <data>/cache``)
is keyed by a SHA-256 over the shards' names and bytes, the domain's feature schema version and
the graph options: changed data, schema or options build anew, unchanged ones load the file
(``torch.load(..., weights_only=True)``; only plain tensors and strings are stored).

With ``edge_features`` the set also holds ``edge_attr (total edges, D)``, the domain's per-edge
features (the optional ``GraphBatch.edge_attr``, aligned with ``edge_index``); without it
nothing about the set, its cache key or its cache file changes.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from antplan.anticipation.labels import (
    EnvLabels,
    dataset_checksums,
    read_shard,
    read_shard_env_json,
    verify_shard,
)
from antplan.core.domain import GraphBatch, GraphEncoder
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path
from antplan.domains import env_from_json, get_domain

log = logging.getLogger(__name__)

CACHE_VERSION = 1
"""Layout of the cache file itself (independent of the feature schema)."""
_FIELDS = ("x", "edge_index", "node_ptr", "edge_ptr", "y", "env_seed", "state_index")


@dataclass
class GraphSet:
    """Graphs ``0..G-1``; graph ``g`` has nodes ``node_ptr[g]:node_ptr[g+1]`` of ``x`` and edges
    ``edge_ptr[g]:edge_ptr[g+1]`` of ``edge_index`` (node indices local to the graph)."""

    x: torch.Tensor  # (total nodes, F) float32
    edge_index: torch.Tensor  # (2, total edges) int64, local indices
    node_ptr: torch.Tensor  # (G + 1,) int64
    edge_ptr: torch.Tensor  # (G + 1,) int64
    y: torch.Tensor  # (G,) float64, V_AP in cost units
    env_seed: torch.Tensor  # (G,) int64
    state_index: torch.Tensor  # (G,) int64, row in the environment's shard
    domain: str  # the registered domain of every environment (not a tensor: not in _FIELDS)
    edge_attr: torch.Tensor | None = None  # (total edges, D) float32, with edge features only

    def __len__(self) -> int:
        return len(self.y)

    def __getitem__(self, g: int):
        """Graph ``g`` as a PyTorch Geometric ``Data``."""
        from torch_geometric.data import Data

        n0, n1 = int(self.node_ptr[g]), int(self.node_ptr[g + 1])
        e0, e1 = int(self.edge_ptr[g]), int(self.edge_ptr[g + 1])
        extra = {} if self.edge_attr is None else {"edge_attr": self.edge_attr[e0:e1]}
        return Data(
            x=self.x[n0:n1], edge_index=self.edge_index[:, e0:e1], y=self.y[g : g + 1], **extra
        )

    def to_dict(self) -> dict[str, torch.Tensor]:
        out = {k: getattr(self, k) for k in _FIELDS}
        return out if self.edge_attr is None else {**out, "edge_attr": self.edge_attr}

    def epoch(self, order: torch.Tensor, batch_size: int) -> EpochLayout:
        """All graphs in ``order``, laid out so that batch ``k`` is one contiguous slice."""
        order = order.to(torch.int64)
        n_nodes = (self.node_ptr[1:] - self.node_ptr[:-1])[order]
        n_edges = (self.edge_ptr[1:] - self.edge_ptr[:-1])[order]
        node_ids = _ranges(self.node_ptr[order], n_nodes)
        edge_ids = _ranges(self.edge_ptr[order], n_edges)
        node_cum = torch.cumsum(n_nodes, 0) - n_nodes  # start of each graph in the epoch
        pos = torch.arange(len(order))
        batch_start = (pos // batch_size) * batch_size
        offset = node_cum - node_cum[batch_start]  # start of each graph within its batch
        edges = self.edge_index[:, edge_ids] + torch.repeat_interleave(offset, n_edges)
        batch = torch.repeat_interleave(pos % batch_size, n_nodes)
        bounds = torch.arange(0, len(order) + batch_size, batch_size).clamp_(max=len(order))
        cum_n = torch.cat([torch.zeros(1, dtype=torch.int64), torch.cumsum(n_nodes, 0)])
        cum_e = torch.cat([torch.zeros(1, dtype=torch.int64), torch.cumsum(n_edges, 0)])
        return EpochLayout(
            x=self.x[node_ids],
            edge_index=edges,
            batch=batch,
            y=self.y[order],
            graph_bounds=bounds.tolist(),
            node_bounds=cum_n[bounds].tolist(),
            edge_bounds=cum_e[bounds].tolist(),
            edge_attr=None if self.edge_attr is None else self.edge_attr[edge_ids],
        )


@dataclass
class EpochLayout:
    """One epoch's graphs, concatenated in batch order (see :meth:`GraphSet.epoch`)."""

    x: torch.Tensor
    edge_index: torch.Tensor
    batch: torch.Tensor
    y: torch.Tensor
    graph_bounds: list[int]
    node_bounds: list[int]
    edge_bounds: list[int]
    edge_attr: torch.Tensor | None = None

    def __len__(self) -> int:
        return len(self.graph_bounds) - 1

    def __getitem__(self, k: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Batch ``k`` as ``(x, edge_index, batch, y)``, views of the epoch's tensors."""
        n0, n1 = self.node_bounds[k], self.node_bounds[k + 1]
        e0, e1 = self.edge_bounds[k], self.edge_bounds[k + 1]
        g0, g1 = self.graph_bounds[k], self.graph_bounds[k + 1]
        return self.x[n0:n1], self.edge_index[:, e0:e1], self.batch[n0:n1], self.y[g0:g1]

    def edges_of(self, k: int) -> torch.Tensor | None:
        """Edge features ``(E_k, D)`` of batch ``k`` (None: the set has none)."""
        if self.edge_attr is None:
            return None
        return self.edge_attr[self.edge_bounds[k] : self.edge_bounds[k + 1]]


def _ranges(starts: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Concatenation of ``arange(s, s + n)`` for each pair (vectorised)."""
    total = int(lengths.sum())
    if total == 0:
        return torch.zeros(0, dtype=torch.int64)
    seg_start = torch.cumsum(lengths, 0) - lengths
    return torch.arange(total) - torch.repeat_interleave(seg_start - starts, lengths)


def build_graphs(
    labels: Sequence[EnvLabels], robot: bool = False, edge_features: bool = False
) -> GraphSet:
    """Graphs of every labelled state (vectorised per environment); one domain only."""
    domain = _one_domain([el.env.domain for el in labels])
    encoder = get_domain(domain).graph
    xs, edges, n_nodes, n_edges, ys, seeds, rows, attrs = [], [], [], [], [], [], [], []
    for el in labels:
        g = encoder.state_graphs(el.env, el.states, robot)
        n_states, n = g.x.shape[0], g.n_nodes
        dyn = g.dynamic_edges
        if (dyn < n).all():
            static = np.broadcast_to(g.static_edges, (n_states, *g.static_edges.shape))
            e = np.concatenate([static, dyn], axis=2)  # (B, 2, E)
            edges.append(e.transpose(1, 0, 2).reshape(2, -1))
            n_edges.append(np.full(n_states, e.shape[2]))
        else:  # some padded dynamic slot (blockworld: a held block): drop it state by state
            per = [g.graph(b)[1] for b in range(n_states)]
            edges.extend(per)
            n_edges.append(np.array([p.shape[1] for p in per]))
        if edge_features:
            attrs.append(kept_edge_attr(g, domain))
        xs.append(g.x.reshape(-1, g.x.shape[2]))
        n_nodes.append(np.full(n_states, n))
        ys.append(np.asarray(el.v_ap, dtype=np.float64))
        seeds.append(np.full(n_states, el.env.seed))
        rows.append(np.arange(n_states))

    def ptr(counts: list[np.ndarray]) -> torch.Tensor:
        c = np.concatenate(counts).astype(np.int64)
        return torch.from_numpy(np.concatenate([[0], np.cumsum(c)]))

    return GraphSet(
        x=torch.from_numpy(np.concatenate(xs).astype(np.float32)),
        edge_index=torch.from_numpy(np.concatenate(edges, axis=1).astype(np.int64)),
        node_ptr=ptr(n_nodes),
        edge_ptr=ptr(n_edges),
        y=torch.from_numpy(np.concatenate(ys)),
        env_seed=torch.from_numpy(np.concatenate(seeds).astype(np.int64)),
        state_index=torch.from_numpy(np.concatenate(rows).astype(np.int64)),
        domain=domain,
        edge_attr=torch.from_numpy(np.concatenate(attrs).astype(np.float32)) if attrs else None,
    )


def kept_edge_attr(g: GraphBatch, domain: str) -> np.ndarray:
    """``g.edge_attr`` of the edges the graphs keep (padded dynamic slots dropped), state by
    state in edge order: ``(sum of kept edges, D)`` float32."""
    attr = getattr(g, "edge_attr", None)
    if attr is None:
        raise AntplanError(f"--edge-features: the {domain} graph encoder provides no edge features")
    n_static = g.static_edges.shape[1]
    keep = np.concatenate(
        [np.ones((len(attr), n_static), dtype=bool), g.dynamic_edges[:, 0, :] < g.n_nodes], axis=1
    )
    return np.asarray(attr, dtype=np.float32)[keep]


def _one_domain(names: Sequence[str]) -> str:
    """The one domain of a data set's environments (an empty set has none)."""
    if not names:
        raise AntplanError("data set has no labelled states")
    mixed = sorted(set(names))
    if len(mixed) > 1:
        raise AntplanError(f"data set mixes domains {', '.join(mixed)}; expected one")
    return names[0]


def dataset_domain(shards: Sequence[Path]) -> str:
    """The domain of a data set, from its first shard's environment (read without the rows)."""
    if not shards:
        raise AntplanError("data set has no labelled states")
    try:
        env = env_from_json(read_shard_env_json(shards[0]))
    except (AntplanError, ValueError) as exc:
        raise AntplanError(f"{shards[0]}: antplan.env metadata: {exc}") from None
    return env.domain


def fingerprint(
    shards: Sequence[Path], robot: bool, encoder: GraphEncoder, edge_features: bool = False
) -> str:
    """SHA-256 over the shards' names and bytes, the feature schema and the graph options
    (``edge_features`` is among them only when set, so older keys stay what they were).

    The domain itself is not hashed: it is in the shards' bytes (their env JSON), so the
    blockworld keys stayed what they were before domains existed.
    """
    h = hashlib.sha256()
    options = {
        "schema": encoder.feature_schema_version,
        "robot": bool(robot),
        "cache": CACHE_VERSION,
        **({"edge_features": True} if edge_features else {}),
    }
    h.update(json.dumps(options, sort_keys=True).encode())
    for p in shards:
        h.update(p.name.encode() + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def load_graphs(
    folder: str | os.PathLike,
    robot: bool = False,
    cache_dir: str | os.PathLike | None = None,
    use_cache: bool = True,
    edge_features: bool = False,
) -> tuple[GraphSet, bool]:
    """The data set's graphs (with ``edge_attr`` when ``edge_features``), from the cache when
    its fingerprint matches.

    Returns ``(graphs, built)``; ``built`` is True when the graphs were built (and cached) now.
    """
    pairs = dataset_checksums(folder)
    for shard, sha in pairs:  # a damaged or uncertified shard is refused by name
        verify_shard(shard, sha)
    shards = [shard for shard, _ in pairs]
    domain = dataset_domain(shards)
    fp = fingerprint(shards, robot, get_domain(domain).graph, edge_features)
    cache = Path(cache_dir) if cache_dir is not None else Path(folder) / "cache"
    path = cache / f"graphs-{fp[:20]}.pt"
    if use_cache and path.is_file():
        try:
            data = torch.load(path, weights_only=True)
            if data.get("fingerprint") == fp:
                attr = data.get("edge_attr") if edge_features else None
                return GraphSet(
                    **{k: data[k] for k in _FIELDS}, domain=domain, edge_attr=attr
                ), False
        except Exception:  # unreadable cache: rebuild it
            pass
    graphs = build_graphs([read_shard(p, sha) for p, sha in pairs], robot, edge_features)
    if use_cache:
        try:
            with atomic_path(path) as tmp:
                torch.save({"fingerprint": fp, **graphs.to_dict()}, tmp)
        except (AntplanError, OSError) as exc:  # e.g. a read-only data set: go on uncached
            log.warning("graph cache not written (%s)", exc)
    return graphs, True
