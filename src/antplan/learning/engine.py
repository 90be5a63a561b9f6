"""Training engines: how the steps of the paper's training are computed (``TrainConfig.engine``).

Both engines run the same training: batches of ``batch_size`` graphs taken in the epoch's
``order``, the MAE between the predictions and ``V_AP / target_scale``, and Adam (betas 0.9 and
0.999, eps 1e-8, no weight decay) at a fixed learning rate, from the weights of the
:class:`~antplan.learning.model.AntModel` they are given.

- ``pyg`` (:class:`PygEngine`, the reference): the PyG model step by step, with autograd and
  torch's fused Adam.
- ``native`` (:class:`NativeEngine`, SAGE models only): the extension ``antplan._sage``
  (native/sage.cpp) holds the weights and Adam's state and runs the forward pass, the MAE, a
  hand-written backward pass and the Adam update in C++, hundreds of steps per call. The loss is
  a separate piece: :meth:`NativeEngine.forward` gives a batch's predictions,
  :meth:`NativeEngine.backward` takes dL/dpred, :meth:`NativeEngine.adam_step` applies the
  update, so another loss only has to supply its gradient. Its sums have a fixed order and it
  is compiled without FMA contraction, so it gives the same bits on every x86-64 machine.

tests/learning/test_engine.py compares the two step by step (loss, every gradient, the updated
weights) on both domains' graphs. After training, the weights are loaded back into the
AntModel, so the checkpoint and everything downstream are made the same way on both engines.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from types import ModuleType

import numpy as np
import torch

from antplan.core.errors import AntplanError
from antplan.learning.dataset import GraphSet
from antplan.learning.model import NEGATIVE_SLOPE, AntModel

ENGINES = ("native", "pyg")
BETAS = (0.9, 0.999)
EPS = 1e-8
EVAL_BATCH = 2048
STEPS_PER_CALL = 256
"""Native steps per call into C++ (the progress bar moves once per call)."""

Progress = Callable[[Iterable[int], str], Iterable[int]]
"""Wraps the steps of an epoch (``progress(range(n_steps), "epoch 1/10")``), e.g. a tqdm bar."""

REBUILD_HINT = (
    "rebuild it: pip install --force-reinstall --no-deps . (developers: pip install -e .)"
)


def native_module() -> ModuleType:
    """The extension module ``antplan._sage``, or an AntplanError saying how to rebuild it."""
    try:
        from antplan import _sage
    except ImportError as exc:
        raise AntplanError(
            f"the native training engine antplan._sage is not available ({exc}); {REBUILD_HINT}"
        ) from None
    return _sage


def engine_for(name: str, model: AntModel, lr: float) -> PygEngine | NativeEngine:
    """The engine ``name`` (one of :data:`ENGINES`) training ``model`` at learning rate ``lr``."""
    if name == "native":
        return NativeEngine(model, lr)
    if name == "pyg":
        return PygEngine(model, lr)
    raise AntplanError(f"training engine {name!r}, expected one of {ENGINES}")


def _diverged(loss: float, label: str, step: int) -> AntplanError:
    return AntplanError(
        f"training diverged: the loss is {loss} in {label}, step {step}; "
        "nothing was written (try a smaller learning rate)"
    )


@torch.inference_mode()
def predict(model: AntModel, graphs: GraphSet, scale: float) -> np.ndarray:
    """Model estimates (cost units) of every graph, in order, through the PyG model."""
    model.eval()
    layout = graphs.epoch(torch.arange(len(graphs)), EVAL_BATCH)
    out = []
    for k in range(len(layout)):
        x, ei, batch, y = layout[k]
        out.append(model(x, ei, batch, len(y), layout.edges_of(k)).double() * scale)
    return torch.cat(out).numpy() if out else np.zeros(0)


class PygEngine:
    """The reference: the PyG model, autograd and torch's fused Adam, one step at a time."""

    name = "pyg"

    def __init__(self, model: AntModel, lr: float):
        self.model = model
        self.opt = torch.optim.Adam(model.parameters(), lr=lr, betas=BETAS, eps=EPS, fused=True)

    def epoch(
        self,
        graphs: GraphSet,
        order: torch.Tensor,
        y_scaled: torch.Tensor,
        batch_size: int,
        label: str,
        progress: Progress | None = None,
    ) -> float:
        """One pass over ``graphs`` in ``order``, one Adam step per batch, against ``y_scaled``
        (float32, indexed by graph); the sum over graphs of |error| as trained (scaled units)."""
        self.model.train()
        layout = graphs.epoch(order, batch_size)
        y = y_scaled[order]
        abs_sum = torch.zeros((), dtype=torch.float64)
        steps = range(len(layout))
        for k in progress(steps, label) if progress is not None else steps:
            x, ei, batch, _ = layout[k]
            g0, g1 = layout.graph_bounds[k], layout.graph_bounds[k + 1]
            pred = self.model(x, ei, batch, g1 - g0, layout.edges_of(k))
            loss = (pred - y[g0:g1]).abs().mean()
            if not bool(torch.isfinite(loss)):
                raise _diverged(float(loss.detach()), label, k + 1)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            abs_sum += loss.detach() * (g1 - g0)
        return float(abs_sum)

    def predict(self, graphs: GraphSet, scale: float) -> np.ndarray:
        return predict(self.model, graphs, scale)

    def state_dict(self) -> dict[str, torch.Tensor]:
        """A copy of the current weights."""
        return {k: v.detach().clone() for k, v in self.model.state_dict().items()}


class NativeEngine:
    """The SAGE model's training in C++ (antplan._sage), from and back to an AntModel."""

    name = "native"

    def __init__(self, model: AntModel, lr: float, isa: str = "auto"):
        c = model.config
        if c.arch != "sage":
            raise AntplanError(
                f"training engine 'native': trains arch 'sage' only, got {c.arch!r} "
                "(use engine 'pyg')"
            )
        self._sage = native_module()
        self.model = model
        self._names = [name for name, _ in model.named_parameters()]
        self._shapes = [tuple(p.shape) for _, p in model.named_parameters()]
        self.net = self._sage.Net(
            [c.in_features, *c.layer_widths],
            c.pool == "mean+add",
            NEGATIVE_SLOPE,
            lr,
            *BETAS,
            EPS,
            isa,
        )
        self.net.set_params(self._flat(dict(model.named_parameters())))
        self._graphs: dict[int, tuple[GraphSet, object]] = {}

    @property
    def isa(self) -> str:
        """The code path running: ``avx2`` or ``baseline``."""
        return self.net.isa

    def _flat(self, tensors: dict[str, torch.Tensor]) -> np.ndarray:
        parts = [tensors[name].detach().reshape(-1).to(torch.float32) for name in self._names]
        return torch.cat(parts).numpy()

    def _split(self, flat: np.ndarray) -> dict[str, torch.Tensor]:
        out, start = {}, 0
        for name, shape in zip(self._names, self._shapes, strict=True):
            size = math.prod(shape)
            out[name] = torch.from_numpy(flat[start : start + size].copy()).reshape(shape)
            start += size
        return out

    def graphs(self, gs: GraphSet) -> object:
        """``gs`` as the engine's graph set (converted once per GraphSet object)."""
        cached = self._graphs.get(id(gs))
        if cached is None or cached[0] is not gs:
            native = self._sage.Graphs(
                gs.x.numpy(), gs.edge_index.numpy(), gs.node_ptr.numpy(), gs.edge_ptr.numpy()
            )
            cached = self._graphs[id(gs)] = (gs, native)
        return cached[1]

    def epoch(
        self,
        graphs: GraphSet,
        order: torch.Tensor,
        y_scaled: torch.Tensor,
        batch_size: int,
        label: str,
        progress: Progress | None = None,
    ) -> float:
        """As :meth:`PygEngine.epoch`, :data:`STEPS_PER_CALL` steps per call into C++."""
        native = self.graphs(graphs)
        order_np = order.to(torch.int64).numpy()
        y = y_scaled.to(torch.float32).numpy()
        n_steps = -(-len(order_np) // batch_size)
        steps = range(n_steps)
        abs_sum, done = 0.0, 0
        for k in progress(steps, label) if progress is not None else steps:
            if k < done:
                continue
            done = min(k + STEPS_PER_CALL, n_steps)
            part, failed, loss = self.net.train_mae(native, order_np, y, batch_size, k, done)
            abs_sum += part
            if failed >= 0:
                raise _diverged(loss, label, failed + 1)
        return abs_sum

    def forward(self, graphs: GraphSet, ids: np.ndarray) -> np.ndarray:
        """Predictions (float32, scaled units) of graphs ``ids``, kept for :meth:`backward`."""
        return self.net.forward(self.graphs(graphs), np.asarray(ids, dtype=np.int64))

    def backward(self, dpred: np.ndarray) -> dict[str, torch.Tensor]:
        """The gradients of a loss whose derivative by the last :meth:`forward` is ``dpred``."""
        self.net.backward(np.asarray(dpred, dtype=np.float32))
        return self._split(self.net.grad())

    def adam_step(self, grads: dict[str, torch.Tensor] | None = None) -> None:
        """One Adam update with the gradients of the last :meth:`backward` (or ``grads``)."""
        if grads is not None:
            self.net.set_grad(self._flat(grads))
        self.net.adam_step()

    def predict(self, graphs: GraphSet, scale: float) -> np.ndarray:
        """Estimates (cost units, float64) of every graph, in order, by the native forward pass."""
        ids = np.arange(len(graphs), dtype=np.int64)
        return self.net.predict(self.graphs(graphs), ids).astype(np.float64) * scale

    def state_dict(self) -> dict[str, torch.Tensor]:
        """A copy of the current weights, as the AntModel names them."""
        return self._split(self.net.params())

    def load_adam_state(self, opt: torch.optim.Optimizer) -> None:
        """Take over the moments and step count of a torch Adam over the same model's
        parameters, in their order (for step-by-step comparisons)."""
        params = [p for group in opt.param_groups for p in group["params"]]
        if len(params) != len(self._names):
            raise AntplanError(
                f"optimizer state: {len(params)} parameters, the model has {len(self._names)}"
            )
        states = [opt.state[p] for p in params]
        steps = {int(s["step"]) for s in states}
        if len(steps) != 1:
            raise AntplanError(f"optimizer state: parameters at different steps {sorted(steps)}")
        m = torch.cat([s["exp_avg"].reshape(-1) for s in states]).numpy()
        v = torch.cat([s["exp_avg_sq"].reshape(-1) for s in states]).numpy()
        self.net.set_adam_state(m, v, steps.pop())

    def load_weights(self, weights: dict[str, torch.Tensor]) -> None:
        """Set the engine's weights (e.g. to a PyG model's, for comparisons)."""
        self.net.set_params(self._flat(weights))
