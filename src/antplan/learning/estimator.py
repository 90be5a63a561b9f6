"""The learned anticipatory-cost estimator: ``Estimator.load(path)(env, states) -> V_hat_AP``.

``est(env, states)`` returns float64 estimates of V_AP (paper Eq. 3) in cost units, one per
state, computed in batches by :class:`~antplan.learning.fast.FastForward` (the trained PyG
model's weights, a dense pass that reuses the environment's static graph structure). Results do
not depend on how states are batched (up to float32 rounding). ``naive(env, states)`` is the
obvious path, one PyG graph at a time, kept as the reference. A model with edge features
(``config.edge_dim > 0``) reads the domain's ``GraphBatch.edge_attr``. Graphs come from the env's
domain (``domain_of(env).graph``), so one estimator class serves every registered domain; a
loaded estimator only accepts envs of the domain it was trained on.
"""

from __future__ import annotations

import functools
import os
import weakref
from collections.abc import Sequence

import numpy as np
import torch

from antplan.core.domain import Env, GraphBatch, GraphEncoder, State
from antplan.core.errors import AntplanError
from antplan.domains import domain_of
from antplan.learning.checkpoint import Checkpoint, load_checkpoint
from antplan.learning.dataset import kept_edge_attr
from antplan.learning.fast import CHUNK, StaticStructure, fast_forward
from antplan.learning.model import NEGATIVE_SLOPE, AntModel, ModelConfig


class Estimator:
    """A trained model plus its graph options and target scale; callable on (env, states).

    The paper's architecture runs on the native kernel (:func:`native_sage`) when it is built;
    a loaded one then builds the PyG model only when something asks for :attr:`model` (its
    torch paths, :meth:`naive`)."""

    def __init__(
        self,
        model: AntModel,
        target_scale: float = 1.0,
        robot: bool = False,
        threads: int | None = 1,
        domain: str | None = None,
    ):
        model.eval()
        self._source: AntModel | Checkpoint = model
        self._setup(model.config, model.state_dict(), target_scale, robot, threads, domain)

    def _setup(self, config, weights, target_scale, robot, threads, domain) -> None:
        self.config = config
        self.domain = domain
        """The domain the model was trained on (None: any, e.g. an untrained model)."""
        self.target_scale = float(target_scale)
        self.robot = bool(robot)
        self.threads = threads
        """torch intra-op threads during a call (default 1: callers parallelise over processes,
        and intra-op threads that spin on an oversubscribed machine are slower than one; None
        leaves torch's setting alone)."""
        self._native = native_sage(config, weights)
        self._edges = config.edge_dim > 0
        self._static: weakref.WeakKeyDictionary[Env, StaticStructure] = weakref.WeakKeyDictionary()

    @classmethod
    def load(cls, path: str | os.PathLike, threads: int | None = 1) -> Estimator:
        """Load a checkpoint written by ``antplan train`` (one-line AntplanError if unusable)."""
        ck = load_checkpoint(path)
        est = cls.__new__(cls)
        est._source = ck
        est._setup(ck.config, ck.state_dict, ck.target_scale, ck.robot, threads, ck.domain)
        return est

    @property
    def model(self) -> AntModel:
        """The PyG model (eval mode) whose weights the estimator uses."""
        return self._source if isinstance(self._source, AntModel) else self._source.model

    def parameters(self) -> list[tuple[str, torch.Tensor]]:
        """The model's parameters by name (from the checkpoint, without building the model)."""
        if isinstance(self._source, AntModel):
            return list(self._source.named_parameters())
        return list(self._source.state_dict.items())

    @functools.cached_property
    def _fast(self):
        return fast_forward(self.model)

    def _encoder(self, env: Env) -> GraphEncoder:
        """The graph encoder of ``env``'s domain, which must be the model's."""
        if self.domain is not None and env.domain != self.domain:
            raise AntplanError(
                f"environment {env.seed} is a {env.domain} env; the model was trained on "
                f"{self.domain}"
            )
        return domain_of(env).graph

    def _structure(self, env: Env, graphs: GraphBatch) -> StaticStructure:
        st = self._static.get(env)
        if st is None:
            st = StaticStructure.from_edges(graphs.n_nodes, graphs.static_edges)
            self._static[env] = st
        return st

    def __call__(self, env: Env, states: Sequence[State], chunk: int = CHUNK) -> np.ndarray:
        """Estimated V_AP of every state, float64 ``(len(states),)``, cost units."""
        if len(states) == 0:
            return np.zeros(0, dtype=np.float64)
        graphs = self._encoder(env).state_graphs(env, states, self.robot)
        if self._native is not None:
            src, dst = (np.ascontiguousarray(e, dtype=np.int64) for e in graphs.static_edges)
            x = np.ascontiguousarray(graphs.x, dtype=np.float32)
            dyn = np.ascontiguousarray(graphs.dynamic_edges, dtype=np.int64)
            return self._native.forward(x, src, dst, dyn).astype(np.float64) * self.target_scale
        attr = self._edge_attr(env, graphs) if self._edges else None
        with torch.inference_mode(), _threads(self.threads):
            st = self._structure(env, graphs)
            out = self._fast(st, graphs.x, graphs.dynamic_edges, chunk, edge_attr=attr)
        return out.double().numpy() * self.target_scale

    def naive(self, env: Env, states: Sequence[State]) -> np.ndarray:
        """The same estimates through the PyG model, one graph per forward call (reference)."""
        out = np.empty(len(states), dtype=np.float64)
        encoder = self._encoder(env)
        batch = None
        with torch.inference_mode(), _threads(self.threads):
            for i, s in enumerate(states):
                ea = None
                if self._edges:  # one state's graph and edge features, from a batch of one
                    one = encoder.state_graphs(env, [s], self.robot)
                    x, ei = one.graph(0)
                    ea = torch.from_numpy(kept_edge_attr(one, env.domain))
                else:
                    x, ei = encoder.state_graph(env, s, self.robot)
                if batch is None or batch.shape[0] != x.shape[0]:
                    batch = torch.zeros(x.shape[0], dtype=torch.int64)
                y = self.model(torch.from_numpy(x), torch.from_numpy(ei), batch, 1, ea)
                out[i] = float(y) * self.target_scale
        return out

    def _edge_attr(self, env: Env, graphs: GraphBatch) -> np.ndarray:
        """The batch's ``edge_attr (B, E, D)``, checked against the model's ``edge_dim``."""
        attr = getattr(graphs, "edge_attr", None)
        want = self.model.config.edge_dim
        if attr is None or attr.shape[-1] != want:
            got = "none" if attr is None else f"{attr.shape[-1]} columns"
            raise AntplanError(
                f"environment {env.seed}: the model reads {want} edge feature columns; the "
                f"{env.domain} graphs have {got}"
            )
        return attr


def native_sage(config: ModelConfig, weights: dict[str, torch.Tensor]):
    """The native inference kernel (native/sage_infer.cpp) loaded with a model's weights (its
    ``state_dict``), for the paper's architecture; None for another one or without the
    extension (then the torch path). Its outputs are the model's up to float32 rounding, with a
    fixed summation order. The weights are copied: later changes to the model are not seen."""
    if config.arch != "sage":
        return None
    try:
        from antplan import _gnn
    except ImportError:  # pragma: no cover - exercised only without a build
        return None
    if _gnn.abi_version() != _GNN_ABI:  # pragma: no cover - a stale build
        return None

    def f32(key: str) -> np.ndarray:
        return np.ascontiguousarray(weights[key].detach().numpy(), dtype=np.float32)

    layers = range(config.layers)
    return _gnn.SageModel(
        [f32(f"convs.{k}.lin_l.weight") for k in layers],
        [f32(f"convs.{k}.lin_l.bias") for k in layers],
        [f32(f"convs.{k}.lin_r.weight") for k in layers],
        f32("head.weight").reshape(-1),
        float(weights["head.bias"].reshape(-1)[0]),
        config.pool == "mean+add",
        NEGATIVE_SLOPE,
    )


_GNN_ABI = 1


class _threads:
    """Context manager: run with ``n`` torch threads, then restore (None: no change)."""

    def __init__(self, n: int | None):
        self.n, self.before = n, None

    def __enter__(self) -> None:
        if self.n is not None:
            self.before = torch.get_num_threads()
            torch.set_num_threads(self.n)

    def __exit__(self, *exc) -> None:
        if self.before is not None:
            torch.set_num_threads(self.before)
