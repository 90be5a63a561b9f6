"""The anticipatory-cost GNN (paper V-C): 3 x (SAGEConv + LeakyReLU), mean pool, linear head.

Each layer is PyTorch Geometric's ``SAGEConv`` with mean aggregation (GraphSAGE, Hamilton et
al. 2017). For node ``i`` with in-neighbours ``N(i)`` (sources ``j`` of edges ``j -> i``) and
input features ``x_j``, layer ``k`` computes

    h_i = W_1 x_i + W_2 * (1/|N(i)|) * sum_{j in N(i)} x_j + b,      x_i' = LeakyReLU(h_i)

with ``W_1`` = ``lin_r.weight`` (the root weight, no bias), ``W_2`` = ``lin_l.weight`` and
``b`` = ``lin_l.bias``; the mean over an empty neighbourhood is 0. After three layers the graph
is read out as ``V_hat(s) = w . (1/|V|) sum_i x_i''' + c`` (global mean pool, linear head) and
trained to estimate V_AP(s) (paper Eq. 3), possibly divided by a target scale (see train.py).

Default hidden size 32: as accurate as 64 on the test environments and 1.6x faster at
inference (docs/learning.md has the measurement).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn
from torch_geometric.nn import SAGEConv, global_mean_pool

from antplan.core.errors import AntplanError

NEGATIVE_SLOPE = 0.01
"""LeakyReLU slope (PyTorch's default)."""


@dataclass(frozen=True)
class ModelConfig:
    """The model's shape; stored in checkpoints."""

    in_features: int = 11
    """Node feature width (the domain's feature schema)."""
    hidden: int = 32
    """Width of every SAGEConv layer."""
    layers: int = 3
    """Number of SAGEConv layers (the paper: 3)."""

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> ModelConfig:
        try:
            return cls(**{k: int(v) for k, v in data.items()})
        except (TypeError, ValueError) as exc:
            raise AntplanError(f"model config: {exc}") from None


class AntModel(nn.Module):
    """Graphs -> one scalar per graph (the normalised anticipatory cost)."""

    def __init__(self, config: ModelConfig | None = None):
        super().__init__()
        self.config = config or ModelConfig()
        c = self.config
        widths = [c.in_features] + [c.hidden] * c.layers
        self.convs = nn.ModuleList(
            SAGEConv(a, b, aggr="mean") for a, b in zip(widths[:-1], widths[1:], strict=True)
        )
        self.head = nn.Linear(c.hidden, 1)

    def forward(
        self,
        x: torch.Tensor,
        edge_index: torch.Tensor,
        batch: torch.Tensor,
        num_graphs: int | None = None,
    ) -> torch.Tensor:
        """``(num_graphs,)`` outputs for node features ``x``, edges and the node->graph map."""
        for conv in self.convs:
            x = F.leaky_relu(conv(x, edge_index), NEGATIVE_SLOPE)
        return self.head(global_mean_pool(x, batch, num_graphs)).squeeze(-1)
