"""The anticipatory-cost GNN: the paper's (V-C) by default, the follow-up's as a choice.

``arch = "sage"`` (the paper, the default): 3 x (SAGEConv + LeakyReLU), mean pool, linear head.
Each layer is PyTorch Geometric's ``SAGEConv`` with mean aggregation (GraphSAGE, Hamilton et
al. 2017). For node ``i`` with in-neighbours ``N(i)`` (sources ``j`` of edges ``j -> i``) and
input features ``x_j``, layer ``k`` computes

    h_i = W_1 x_i + W_2 * (1/|N(i)|) * sum_{j in N(i)} x_j + b,      x_i' = LeakyReLU(h_i)

with ``W_1`` = ``lin_r.weight`` (the root weight, no bias), ``W_2`` = ``lin_l.weight`` and
``b`` = ``lin_l.bias``; the mean over an empty neighbourhood is 0. After three layers the graph
is read out as ``V_hat(s) = w . (1/|V|) sum_i x_i''' + c`` (global mean pool, linear head) and
trained to estimate V_AP(s) (paper Eq. 3), possibly divided by a target scale (see train.py).

``arch = "transformer"`` (the restaurant follow-up's ``models/gcn.py``): every layer is
``TransformerConv`` (one head, root weight, Shi et al. 2021) with optional edge features
``e_ji`` (``edge_dim`` columns), then BatchNorm and LeakyReLU (slope 0.1, as the follow-up):

    alpha_ji = softmax_j((W_3 x_i) . (W_4 x_j + W_e e_ji) / sqrt(C)),
    h_i = W_1 x_i + b_1 + sum_{j in N(i)} alpha_ji (W_2 x_j + b_2 + W_e e_ji),
    x_i' = LeakyReLU(BatchNorm(h_i), 0.1).

``pool = "mean+add"`` reads out ``[mean_i x_i, sum_i x_i]`` (width 2H) instead of the mean;
for graphs that all have the same node count (the restaurant: 28) the sum is ``|V|`` times the
mean, so it changes only the head's scaling, not what the model can express.

Default hidden size 32: as accurate as 64 on the test environments and 1.6x faster at
inference (docs/learning.md has the measurement).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from antplan.core.errors import AntplanError

NEGATIVE_SLOPE = 0.01
"""LeakyReLU slope of the SAGE model (PyTorch's default)."""
TRANSFORMER_SLOPE = 0.1
"""LeakyReLU slope of the transformer model (the follow-up's)."""
ARCHS = ("sage", "transformer")
POOLS = ("mean", "mean+add")
_OPTIONAL = {"arch": "sage", "pool": "mean", "widths": (), "edge_dim": 0}
"""Fields added after checkpoint format 1: written only when not these defaults, so the
paper's model keeps its bytes, and a checkpoint without them loads as the paper's model."""


@dataclass(frozen=True)
class ModelConfig:
    """The model's shape; stored in checkpoints."""

    in_features: int = 11
    """Node feature width (the domain's feature schema)."""
    hidden: int = 32
    """Width of every layer (the last layer's width when ``widths`` is given)."""
    layers: int = 3
    """Number of graph layers (the paper: 3)."""
    arch: str = "sage"
    """Layer type: ``sage`` (the paper) or ``transformer`` (the follow-up)."""
    pool: str = "mean"
    """Graph readout: ``mean`` (the paper) or ``mean+add`` (the follow-up)."""
    widths: tuple[int, ...] = ()
    """Per-layer widths (e.g. the follow-up's 256, 128, 32, 8); () = ``hidden`` x ``layers``."""
    edge_dim: int = 0
    """Edge feature columns the layers read (transformer only; 0 = none)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "widths", tuple(self.widths))
        if self.arch not in ARCHS:
            raise AntplanError(f"model config: arch {self.arch!r}, expected one of {ARCHS}")
        if self.pool not in POOLS:
            raise AntplanError(f"model config: pool {self.pool!r}, expected one of {POOLS}")
        if self.widths and (len(self.widths) != self.layers or self.widths[-1] != self.hidden):
            raise AntplanError(
                f"model config: widths {list(self.widths)} need layers = {len(self.widths)} "
                f"and hidden = {self.widths[-1]}"
            )
        if any(w < 1 for w in self.widths):
            raise AntplanError(f"model config: widths {list(self.widths)} must all be >= 1")
        if self.edge_dim < 0 or (self.edge_dim and self.arch != "transformer"):
            raise AntplanError(
                f"model config: edge_dim {self.edge_dim}: expected 0, or > 0 with arch "
                "'transformer' (SAGEConv reads no edge features)"
            )

    @property
    def layer_widths(self) -> tuple[int, ...]:
        """The output width of every layer."""
        return self.widths or (self.hidden,) * self.layers

    def to_json(self) -> dict:
        out: dict = {"in_features": self.in_features, "hidden": self.hidden, "layers": self.layers}
        for key, default in _OPTIONAL.items():
            if getattr(self, key) != default:
                value = getattr(self, key)
                out[key] = list(value) if isinstance(value, tuple) else value
        return out

    @classmethod
    def from_json(cls, data: dict) -> ModelConfig:
        try:
            kw: dict = {k: int(data[k]) for k in ("in_features", "hidden", "layers")}
            kw.update({k: str(data[k]) for k in ("arch", "pool") if k in data})
            if "widths" in data:
                kw["widths"] = tuple(int(w) for w in data["widths"])
            if "edge_dim" in data:
                kw["edge_dim"] = int(data["edge_dim"])
            return cls(**kw)
        except (KeyError, TypeError, ValueError) as exc:
            raise AntplanError(f"model config: {exc}") from None


class AntModel(nn.Module):
    """Graphs -> one scalar per graph (the normalised anticipatory cost)."""

    def __init__(self, config: ModelConfig | None = None):
        from torch_geometric.nn import SAGEConv, TransformerConv  # imported where a model is built

        super().__init__()
        self.config = config or ModelConfig()
        c = self.config
        widths = [c.in_features, *c.layer_widths]
        pairs = list(zip(widths[:-1], widths[1:], strict=True))
        if c.arch == "sage":
            self.convs = nn.ModuleList(SAGEConv(a, b, aggr="mean") for a, b in pairs)
        else:
            edge_dim = c.edge_dim or None
            self.convs = nn.ModuleList(TransformerConv(a, b, edge_dim=edge_dim) for a, b in pairs)
            self.norms = nn.ModuleList(nn.BatchNorm1d(b) for _, b in pairs)
        self.head = nn.Linear(widths[-1] * (2 if c.pool == "mean+add" else 1), 1)

    def forward(
        self,
        x: torch.Tensor,
        edge_index: torch.Tensor,
        batch: torch.Tensor,
        num_graphs: int | None = None,
        edge_attr: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """``(num_graphs,)`` outputs for node features ``x (V, F)``, edges ``(2, E)``, the
        node->graph map ``batch (V,)`` and, for a model with ``edge_dim``, ``edge_attr (E, D)``."""
        if self.config.arch == "sage":
            for conv in self.convs:
                x = F.leaky_relu(conv(x, edge_index), NEGATIVE_SLOPE)
        else:
            if self.config.edge_dim and edge_attr is None:
                raise AntplanError(
                    f"model: reads {self.config.edge_dim} edge feature columns; the graphs "
                    "have none (train with --edge-features on a domain that provides them)"
                )
            ea = edge_attr if self.config.edge_dim else None
            for conv, norm in zip(self.convs, self.norms, strict=True):
                x = F.leaky_relu(norm(conv(x, edge_index, ea)), TRANSFORMER_SLOPE)
        return self.head(readout(x, batch, num_graphs, self.config.pool)).squeeze(-1)


def readout(
    x: torch.Tensor, batch: torch.Tensor, num_graphs: int | None, pool: str
) -> torch.Tensor:
    """Graph vectors ``(G, H)`` (mean) or ``(G, 2H)`` (``[mean, sum]``) of node states ``x``."""
    from torch_geometric.nn import global_add_pool, global_mean_pool

    mean = global_mean_pool(x, batch, num_graphs)
    if pool == "mean":
        return mean
    return torch.cat([mean, global_add_pool(x, batch, num_graphs)], dim=1)
