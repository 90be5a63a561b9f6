"""The native training engine against the PyG reference (engine.py), on both domains' graphs.

Step by step, from the same weights and Adam state, the two engines give the same predictions,
loss, gradient of every parameter and updated weights, up to float32 rounding; two runs of 2
epochs from the same initialisation end at the same weights; the backward pass takes any loss's
gradient; the AVX2 and the baseline code paths give the same bits, whatever the batching; bad
input is refused.

Tolerances (float32: unit roundoff u = 2^-24 = 6e-8; measured maxima over both domains and the
three shapes in brackets). A prediction sums, through the layers, a few hundred products of
values of order 1: |error| <= 1e-5 (1 + |pred|) [2.1e-7; the loss 1.3e-7]. A gradient entry
sums N x 2C products (N ~ 200-220 nodes of a batch), so its rounding error is about N u ~ 1e-5
of the size of the products, which is that of the layer's largest gradient entry, not of the
entry itself (a bias gradient that cancels to ~0 is all rounding): |error| <= 1e-4 x the
layer's largest |gradient| [3.9e-5]. Given the same gradients, Adam's update agrees within
4 u max(1, |w|) [1/8 of it]; with each engine's own gradients, within that plus
4 lr |dg| / (sqrt(v_hat) + eps), what a gradient difference dg can do through one Adam step
[1/8 of it; at the first step, with v_hat ~ eps^2 for a gradient near 0, that is up to 1e-6].
Two epochs (76 steps) run apart: <= 1e-5 [2.2e-7; the paths drift apart after a few hundred
steps, as any two float32 orders of summation do: docs/learning.md].
"""

import numpy as np
import pytest
import torch

from antplan.core.errors import AntplanError
from antplan.learning.dataset import load_graphs
from antplan.learning.engine import NativeEngine, PygEngine, engine_for, native_module
from antplan.learning.model import AntModel, ModelConfig

from .conftest import make_dataset, make_restaurant_dataset

DOMAINS = ["blockworld", "restaurant"]
U = 2.0**-24  # float32 unit roundoff


@pytest.fixture(scope="module")
def graph_sets(tmp_path_factory):
    """300 labelled graphs of each domain (5 environments x 60 states, synthetic labels)."""
    root = tmp_path_factory.mktemp("engine")
    bw = make_dataset(root / "bw", [0, 1, 2, 3, 4], 60)
    rs = make_restaurant_dataset(root / "rs", [0, 1, 2, 3, 4], 60)
    return {"blockworld": load_graphs(bw)[0], "restaurant": load_graphs(rs)[0]}


@pytest.fixture(autouse=True)
def one_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


SHAPES = {
    "mean": dict(pool="mean"),
    "mean+add": dict(pool="mean+add"),
    "4-layers-odd-widths": dict(widths=(20, 9, 13, 5), layers=4, hidden=5),
}


def _model(gs, pool="mean", hidden=16, seed=0, **shape) -> AntModel:
    torch.manual_seed(seed)
    config = ModelConfig(in_features=gs.x.shape[1], hidden=hidden, pool=pool, **shape)
    return AntModel(config)


def _targets(gs) -> torch.Tensor:
    return (gs.y / float(gs.y.mean())).float()


def _layer_of(name: str) -> str:
    return name.rsplit(".", 2)[0] if name.startswith("convs.") else "head"


def _check_gradients(model: AntModel, native: dict[str, torch.Tensor]) -> None:
    """Every parameter's gradient within 1e-4 of its layer's largest PyG gradient entry."""
    scale: dict[str, float] = {}
    for name, p in model.named_parameters():
        layer = _layer_of(name)
        scale[layer] = max(scale.get(layer, 0.0), float(p.grad.abs().max()))
    for name, p in model.named_parameters():
        err = float((native[name] - p.grad).abs().max())
        assert err <= 1e-4 * scale[_layer_of(name)], (name, err, scale[_layer_of(name)])


def _check_adam(model: AntModel, opt, new: dict[str, torch.Tensor], step: int) -> None:
    """Given the same gradients, Adam's update within 4 units of float32 rounding."""
    for name, p in model.named_parameters():
        tol = 4 * U * p.detach().abs().clamp(min=1.0)
        assert bool(((new[name] - p.detach()).abs() <= tol).all()), (step, name)


def _check_step(model, opt, new, grads, step: int) -> None:
    """Each weight within its rounding plus what its gradient's difference can do through one
    Adam step, 4 lr |dg| / (sqrt(v_hat) + eps): with v_hat ~ eps^2 (a gradient near 0 at the
    first step) that amplifies a difference of 1e-11 to 1e-6."""
    for name, p in model.named_parameters():
        st = opt.state[p]
        v_hat = st["exp_avg_sq"] / (1 - 0.999 ** int(st["step"]))
        dg = (grads[name] - p.grad).abs()
        tol = 4 * U * p.detach().abs().clamp(min=1.0) + 4 * 0.01 * dg / (v_hat.sqrt() + 1e-8)
        assert bool(((new[name] - p.detach()).abs() <= tol).all()), (step, name)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("domain", DOMAINS)
def test_every_step_matches_the_pyg_path(graph_sets, domain, shape):
    """2 epochs at batch 8: before each step the native engine takes the PyG model's weights and
    Adam state; the step's predictions, loss, gradients and updated weights then agree."""
    gs = graph_sets[domain]
    model = _model(gs, **SHAPES[shape])
    pyg, native = PygEngine(model, 0.01), NativeEngine(model, 0.01)
    y = _targets(gs)
    gen = torch.Generator().manual_seed(0)
    steps = 0
    for _ in range(2):
        order = torch.randperm(len(gs), generator=gen)
        for start in range(0, len(gs), 8):
            ids = order[start : start + 8]
            native.load_weights(dict(model.named_parameters()))
            if pyg.opt.state:
                native.load_adam_state(pyg.opt)
            x, edges, batch, _ = gs.epoch(ids, len(ids))[0]
            pred = model(x, edges, batch, len(ids))
            loss = (pred - y[ids]).abs().mean()
            got = torch.from_numpy(native.forward(gs, ids.numpy()))
            assert torch.allclose(got, pred.detach(), rtol=1e-5, atol=1e-5)
            got_loss = (got - y[ids]).abs().mean()
            assert abs(float(got_loss) - loss.item()) <= 1e-5 * (1 + loss.item())
            dpred = torch.sign(got - y[ids]) / len(ids)  # the MAE's gradient
            grads = native.backward(dpred.numpy())
            pyg.opt.zero_grad(set_to_none=True)
            loss.backward()
            _check_gradients(model, grads)
            before, state = native.state_dict(), native.net.adam_state()
            pyg.opt.step()
            native.adam_step({name: p.grad for name, p in model.named_parameters()})
            _check_adam(model, pyg.opt, native.state_dict(), steps)  # Adam alone
            native.load_weights(before)
            native.net.set_adam_state(*state)
            native.adam_step(grads)  # the whole step: own gradients, then Adam
            _check_step(model, pyg.opt, native.state_dict(), grads, steps)
            steps += 1
    assert steps == 2 * 38  # 300 graphs: 37 batches of 8 and one of 4, twice


@pytest.mark.parametrize("domain", DOMAINS)
def test_two_epochs_run_apart_end_at_the_same_weights(graph_sets, domain):
    gs = graph_sets[domain]
    runs = []
    for make in (PygEngine, NativeEngine):
        engine = make(_model(gs), 0.01)
        gen = torch.Generator().manual_seed(0)
        total = 0.0
        for epoch in range(2):
            order = torch.randperm(len(gs), generator=gen)
            total += engine.epoch(gs, order, _targets(gs), 8, f"epoch {epoch + 1}/2")
        runs.append((engine.state_dict(), total))
    (pyg, pyg_sum), (native, native_sum) = runs
    assert pyg.keys() == native.keys()
    for name in pyg:
        assert torch.allclose(native[name], pyg[name], rtol=0, atol=1e-5), name
    assert native_sum == pytest.approx(pyg_sum, rel=1e-5)
    assert not torch.equal(pyg["head.weight"], _model(gs).head.weight)  # they did train


@pytest.mark.parametrize("domain", DOMAINS)
def test_backward_takes_any_loss_gradient(graph_sets, domain):
    """The loss is a separate piece: for an arbitrary dL/dpred the gradients are PyG's of
    sum(dpred * pred) (what a ranking loss over decision groups would hand over)."""
    gs = graph_sets[domain]
    model = _model(gs, "mean+add")
    native = NativeEngine(model, 0.01)
    ids = torch.tensor([3, 250, 17, 17, 100, 42, 9])
    dpred = torch.linspace(-2.0, 3.0, len(ids))
    got = native.forward(gs, ids.numpy())
    grads = native.backward(dpred.numpy())
    x, edges, batch, _ = gs.epoch(ids, len(ids))[0]
    pred = model(x, edges, batch, len(ids))
    (pred * dpred).sum().backward()
    assert np.allclose(got, pred.detach().numpy(), rtol=1e-5, atol=1e-5)
    _check_gradients(model, grads)


def _isa_paths() -> list[str]:
    return ["avx2", "baseline"] if native_module().avx2_supported() else ["baseline"]


@pytest.mark.parametrize("domain", DOMAINS)
def test_the_code_paths_and_batchings_give_the_same_bits(graph_sets, domain):
    """One epoch on the AVX2 and on the baseline path: the same weights, bit for bit; a graph's
    prediction is the same alone, in a batch, or in a pass over the whole set."""
    gs = graph_sets[domain]
    order = torch.randperm(len(gs), generator=torch.Generator().manual_seed(1))
    weights, preds = [], []
    for isa in _isa_paths():
        engine = NativeEngine(_model(gs, "mean+add"), 0.01, isa=isa)
        assert engine.isa == isa
        engine.epoch(gs, order, _targets(gs), 8, "epoch 1/1")
        weights.append(engine.state_dict())
        preds.append(engine.predict(gs, 1.0))
        alone = np.concatenate([engine.forward(gs, np.array([g])) for g in range(0, 300, 7)])
        assert np.array_equal(alone, preds[-1][::7].astype(np.float32))
        batch = engine.forward(gs, np.arange(0, 300, 7))
        assert np.array_equal(batch, alone)
    for other, p in zip(weights[1:], preds[1:], strict=True):
        assert all(torch.equal(weights[0][k], other[k]) for k in other)
        assert np.array_equal(preds[0], p)


def test_the_native_engine_refuses_what_it_cannot_train(graph_sets):
    gs = graph_sets["blockworld"]
    transformer = AntModel(ModelConfig(in_features=gs.x.shape[1], arch="transformer"))
    with pytest.raises(AntplanError, match="trains arch 'sage' only"):
        engine_for("native", transformer, 0.01)
    with pytest.raises(AntplanError, match="training engine 'jax'"):
        engine_for("jax", transformer, 0.01)
    restaurant = NativeEngine(_model(graph_sets["restaurant"]), 0.01)
    with pytest.raises(ValueError, match="feature columns"):
        restaurant.forward(gs, np.array([0]))


def test_bad_native_input_is_a_value_error(graph_sets):
    sage = native_module()
    gs = graph_sets["blockworld"]
    x, ei, nptr, eptr = (t.numpy() for t in (gs.x, gs.edge_index, gs.node_ptr, gs.edge_ptr))
    bad = ei.copy()
    bad[1, 5] = 10_000  # an edge to a node outside its graph
    with pytest.raises(ValueError, match="graph 0: edge 5 names a node outside the graph"):
        sage.Graphs(x, bad, nptr, eptr)
    native = NativeEngine(_model(gs), 0.01)
    with pytest.raises(ValueError, match="call forward first"):
        native.backward(np.zeros(8, dtype=np.float32))
    with pytest.raises(ValueError, match=r"graph id 300 out of range \[0, 300\)"):
        native.forward(gs, np.array([0, 300]))
    native.forward(gs, np.arange(8))
    with pytest.raises(ValueError, match="dpred has 3 entries, expected 8"):
        native.backward(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="params has 2 entries"):
        native.net.set_params(np.zeros(2, dtype=np.float32))
    with pytest.raises(ValueError, match="isa must be"):
        NativeEngine(_model(gs), 0.01, isa="avx9")


def test_a_diverging_native_step_names_the_epoch_and_step(graph_sets):
    gs = graph_sets["blockworld"]
    y = _targets(gs).clone()
    y[123] = float("inf")
    order = torch.arange(len(gs))
    with pytest.raises(AntplanError, match=r"loss is inf in epoch 1/3, step 16;"):
        NativeEngine(_model(gs), 0.01).epoch(gs, order, y, 8, "epoch 1/3")
