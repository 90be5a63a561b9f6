"""Fast batched inference for many states of one environment, with the PyG model's own weights.

All states of one environment have the same nodes and the same *static* edges; only a few
*dynamic* edges (location<->block, robot<->place) and node features change. So instead of
collating B separate graphs, hidden states are kept as one dense node-major tensor
``h (P, B, F)`` (``P = N + 1`` rows; row ``N`` is a zero row that padded edges point to) and
each SAGEConv (see model.py for the update equation) is computed as

    sum_{j in N(i)} h_j  =  sum over static edges j -> i of h_j  (index_add over node rows,
                             each row holding all B states)
                          +  sum_k h[nbr[k, i, b], b]  (K gathers of the dynamic in-neighbours)
    h_i' = LeakyReLU(W_2 (sum / |N(i)|) + b + W_1 h_i)  (two GEMMs over all P*B rows)

followed by the mean over the N real nodes (and their sum, for ``pool = "mean+add"``) and the
linear head. ``|N(i)|`` = static in-degree + dynamic in-degree of node ``i`` in state ``b``. This
is exact (same sums, different order), and tested against the PyG model on the same graphs.

Other architectures (``transformer``: attention, BatchNorm, edge features) go through
:class:`CollatedForward`: the B graphs are collated into one PyG batch with array operations
(static edges repeated with node offsets, padded dynamic slots dropped) and the PyG model runs
on it, ``chunk`` states at a time. :func:`fast_forward` picks the path for a model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from antplan.learning.model import NEGATIVE_SLOPE, AntModel

CHUNK = 512
"""States per dense pass (keeps the hidden tensors cache-sized)."""


@dataclass
class StaticStructure:
    """The per-environment part: the static edges and the static in-degree."""

    n_nodes: int
    src: torch.Tensor  # (Es,) int64 static edge sources
    dst: torch.Tensor  # (Es,) int64 static edge targets
    static_degree: torch.Tensor  # (P,) float32

    @classmethod
    def from_edges(cls, n_nodes: int, static_edges: np.ndarray) -> StaticStructure:
        p = n_nodes + 1
        src = torch.as_tensor(static_edges[0], dtype=torch.int64)
        dst = torch.as_tensor(static_edges[1], dtype=torch.int64)
        deg = torch.bincount(dst, minlength=p).to(torch.float32)
        return cls(n_nodes, src, dst, deg)


def dynamic_neighbours(
    n_nodes: int, dynamic_edges: np.ndarray
) -> tuple[torch.Tensor, torch.Tensor]:
    """In-neighbour table of the dynamic edges and their in-degree.

    Returns ``flat (K, P*B)`` int64 row indices into ``h.view(P*B, F)`` (``src * B + b``, or
    the zero row ``N * B + b`` for unused slots) and ``degree (P, B)`` float32.
    """
    n_states = dynamic_edges.shape[0]
    p = n_nodes + 1
    src = dynamic_edges[:, 0, :]
    dst = dynamic_edges[:, 1, :]
    b_idx = np.broadcast_to(np.arange(n_states)[:, None], src.shape)
    keep = dst < n_nodes
    src, dst, b_idx = src[keep], dst[keep], b_idx[keep]
    slot_key = dst * n_states + b_idx  # one (node, state) cell
    degree = np.bincount(slot_key, minlength=p * n_states)
    k = max(int(degree.max(initial=0)), 1)
    if k == 1:  # at most one dynamic in-neighbour per node (no robot node): no sorting
        rank = np.zeros(len(slot_key), dtype=np.int64)
    else:
        order = np.argsort(slot_key, kind="stable")
        slot_key, src = slot_key[order], src[order]
        first = np.searchsorted(slot_key, slot_key, side="left")
        rank = np.arange(len(slot_key)) - first
    flat = np.empty((k, p * n_states), dtype=np.int64)
    flat[:] = n_nodes * n_states + np.tile(np.arange(n_states), p)  # zero row of the same state
    flat[rank, slot_key] = src * n_states + (slot_key % n_states)
    return (
        torch.from_numpy(flat),
        torch.from_numpy(degree.reshape(p, n_states).astype(np.float32)),
    )


class FastForward:
    """The dense forward pass of an :class:`AntModel` (weights shared, not copied)."""

    def __init__(self, model: AntModel):
        self.layers = [
            (conv.lin_l.weight, conv.lin_l.bias, conv.lin_r.weight) for conv in model.convs
        ]
        self.head_w = model.head.weight  # (1, H) or (1, 2H)
        self.head_b = model.head.bias
        self.pool = model.config.pool

    def __call__(
        self,
        static: StaticStructure,
        x: np.ndarray | torch.Tensor,
        dynamic_edges: np.ndarray,
        chunk: int = CHUNK,
        edge_attr: np.ndarray | None = None,
    ) -> torch.Tensor:
        """Model outputs ``(B,)`` for node features ``x (B, N, F)`` and edges ``(B, 2, Ed)``
        (``edge_attr`` is ignored: SAGEConv reads no edge features).

        States are processed ``chunk`` at a time so that the working set stays in cache.
        """
        x = torch.as_tensor(x, dtype=torch.float32)
        dynamic_edges = np.asarray(dynamic_edges)
        outs = [
            self._chunk(static, x[i : i + chunk], dynamic_edges[i : i + chunk])
            for i in range(0, x.shape[0], chunk)
        ]
        return torch.cat(outs) if outs else torch.zeros(0)

    def _chunk(self, static: StaticStructure, x: torch.Tensor, dyn: np.ndarray) -> torch.Tensor:
        n_states, n, f = x.shape
        p = n + 1
        nbr, dyn_deg = dynamic_neighbours(n, dyn)
        inv_deg = (1.0 / (static.static_degree[:, None] + dyn_deg).clamp_(min=1.0)).unsqueeze(-1)
        h = torch.cat([x.transpose(0, 1), x.new_zeros(1, n_states, f)])  # (P, B, F)

        def neighbour_sum(t: torch.Tensor) -> torch.Tensor:  # t (P, B, C) -> sums (P, B, C)
            c = t.shape[2]
            flat = t.reshape(p * n_states, c)
            agg = flat.index_select(0, nbr[0])  # dynamic in-neighbours (zero row if none)
            for kk in range(1, nbr.shape[0]):
                agg += flat.index_select(0, nbr[kk])
            rows = t.reshape(p, n_states * c)
            agg.view(p, n_states * c).index_add_(0, static.dst, rows.index_select(0, static.src))
            return agg.view(p, n_states, c)

        for w_l, b_l, w_r in self.layers:
            width_in, width_out = w_l.shape[1], w_l.shape[0]
            flat = h.reshape(p * n_states, width_in)
            out = torch.addmm(b_l, flat, w_r.t()).view(p, n_states, width_out)
            if width_in <= width_out:  # aggregate in the narrower space (W_2 is linear)
                mean = neighbour_sum(h).mul_(inv_deg).view(p * n_states, width_in)
                out.view(p * n_states, width_out).addmm_(mean, w_l.t())
            else:
                out.addcmul_(neighbour_sum(torch.mm(flat, w_l.t()).view(p, n_states, -1)), inv_deg)
            h = F.leaky_relu_(out, NEGATIVE_SLOPE)
            h[n].zero_()
        pooled = h[:n].mean(0)  # (B, H)
        if self.pool == "mean+add":
            pooled = torch.cat([pooled, h[:n].sum(0)], dim=1)  # (B, 2H)
        return torch.addmm(self.head_b, pooled, self.head_w.t()).squeeze(-1)


class CollatedForward:
    """Batched inference of any :class:`AntModel` through the PyG model on collated graphs."""

    def __init__(self, model: AntModel):
        self.model = model

    def __call__(
        self,
        static: StaticStructure,
        x: np.ndarray | torch.Tensor,
        dynamic_edges: np.ndarray,
        chunk: int = CHUNK,
        edge_attr: np.ndarray | None = None,
    ) -> torch.Tensor:
        """Model outputs ``(B,)`` for ``x (B, N, F)``, edges ``(B, 2, Ed)`` and, for a model
        with edge features, ``edge_attr (B, Es + Ed, D)`` aligned with static + dynamic edges."""
        x = torch.as_tensor(x, dtype=torch.float32)
        dynamic_edges = np.asarray(dynamic_edges)
        outs = []
        for i in range(0, x.shape[0], chunk):
            attr = None if edge_attr is None else edge_attr[i : i + chunk]
            outs.append(self._chunk(static, x[i : i + chunk], dynamic_edges[i : i + chunk], attr))
        return torch.cat(outs) if outs else torch.zeros(0)

    def _chunk(
        self, static: StaticStructure, x: torch.Tensor, dyn: np.ndarray, attr: np.ndarray | None
    ) -> torch.Tensor:
        """One collated forward pass: graph ``b``'s nodes are rows ``b*N .. b*N + N - 1``."""
        n_states, n, f = x.shape
        es = np.stack([static.src.numpy(), static.dst.numpy()])  # (2, Es)
        edges = np.concatenate([np.broadcast_to(es, (n_states, *es.shape)), dyn], axis=2)
        keep = edges[:, 1, :] < n  # (B, E): static edges and the used dynamic slots
        offset = (np.arange(n_states, dtype=np.int64) * n)[:, None]
        src = (edges[:, 0, :] + offset)[keep]
        dst = (edges[:, 1, :] + offset)[keep]
        edge_index = torch.from_numpy(np.stack([src, dst]))
        ea = None if attr is None else torch.from_numpy(np.asarray(attr, np.float32)[keep])
        batch = torch.arange(n_states).repeat_interleave(n)
        return self.model(x.reshape(n_states * n, f), edge_index, batch, n_states, ea)


def fast_forward(model: AntModel) -> FastForward | CollatedForward:
    """The batched forward pass for ``model``: dense for SAGE, collated PyG otherwise."""
    return FastForward(model) if model.config.arch == "sage" else CollatedForward(model)
