"""The fast dense forward (estimator.py/fast.py) against the PyG model it takes its weights from:
equal on the same graphs, batched equals one-at-a-time, independent of the chunk size."""

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch, Data

from antplan.domains.blockworld import State, generate
from antplan.domains.blockworld.graph import state_graph
from antplan.learning.estimator import Estimator
from antplan.learning.model import AntModel, ModelConfig


def _states(env, n, seed):
    rng = np.random.default_rng(seed)
    states = [env.random_state(rng, robot=int(rng.integers(env.n_locations + 1))) for _ in range(n)]
    b = list(states[0].blocks)
    b[1], where = -1, b[1]
    return states + [State(tuple(b), where, 1)]  # one held block: padded dynamic edges


def _pyg(model, env, states, robot):
    data = []
    for s in states:
        x, ei = state_graph(env, s, robot)
        data.append(Data(x=torch.from_numpy(x), edge_index=torch.from_numpy(ei)))
    b = Batch.from_data_list(data)
    with torch.inference_mode():
        return model(b.x, b.edge_index, b.batch, b.num_graphs).double().numpy()


@pytest.mark.parametrize("robot", [False, True])
def test_fast_path_equals_pyg_model(robot):
    torch.manual_seed(1)
    model = AntModel(ModelConfig(hidden=24)).eval()
    # make the biases non-trivial so a dropped term would show
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.1 * torch.randn_like(p))
    est = Estimator(model, target_scale=1.0, robot=robot)
    for seed in (3, 11):
        env = generate(seed)
        states = _states(env, 60, seed)
        fast = est(env, states)
        ref = _pyg(model, env, states, robot)
        assert fast.dtype == np.float64 and fast.shape == (len(states),)
        assert np.abs(fast - ref).max() <= 1e-5 * max(1.0, np.abs(ref).max())
        assert np.ptp(ref) > 1e-3  # the states really differ


def test_batched_equals_one_at_a_time_and_naive():
    torch.manual_seed(2)
    est = Estimator(AntModel(ModelConfig(hidden=16)), target_scale=900.0)
    env = generate(5)
    states = _states(env, 40, 5)
    batched = est(env, states)
    single = np.array([est(env, [s])[0] for s in states])
    naive = est.naive(env, states)
    chunked = est(env, states, chunk=7)
    tol = 1e-4 * np.abs(naive).max()
    assert np.abs(batched - single).max() <= tol
    assert np.abs(batched - naive).max() <= tol
    assert np.abs(batched - chunked).max() <= tol
    assert est(env, []).shape == (0,)


def test_native_kernel_torch_path_and_pyg_agree_and_the_kernel_ignores_batching():
    """The paper's architecture runs on the native kernel; the torch dense path (forced) and
    the PyG model give the same values up to float32 rounding, and the kernel's value of a
    state has the same bits alone, in any batch and in any chunk (a fixed summation order)."""
    torch.manual_seed(3)
    model = AntModel(ModelConfig(hidden=20, pool="mean+add")).eval()
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.1 * torch.randn_like(p))
    est = Estimator(model, target_scale=7.0)
    assert est._native is not None
    env = generate(8)
    states = _states(env, 50, 8)
    native = est(env, states)
    alone = np.concatenate([est(env, [s]) for s in states])
    assert np.array_equal(native, alone) and np.array_equal(native, est(env, states[::-1])[::-1])
    kernel, est._native = est._native, None
    torch_path = est(env, states)
    est._native = kernel
    ref = 7.0 * _pyg(model, env, states, False)
    tol = 1e-5 * max(1.0, np.abs(ref).max())
    assert np.abs(native - ref).max() <= tol and np.abs(torch_path - ref).max() <= tol
    assert np.ptp(ref) > 1e-3


def test_sage_shapes_are_the_model_parameters():
    from antplan.learning.checkpoint import sage_shapes

    for cfg in (ModelConfig(), ModelConfig(in_features=47, hidden=8, layers=4, pool="mean+add"),
                ModelConfig(hidden=8, layers=3, widths=(16, 12, 8))):  # fmt: skip
        model = AntModel(cfg)
        assert {k: tuple(v.shape) for k, v in model.state_dict().items()} == sage_shapes(cfg)


def test_a_loaded_sage_estimator_builds_no_pyg_model_until_asked(tmp_path):
    from antplan.learning.checkpoint import save_checkpoint

    torch.manual_seed(4)
    model = AntModel(ModelConfig(hidden=8))
    path = tmp_path / "m.pt"
    save_checkpoint(path, model, domain="blockworld", target_scale=2.0, robot=False, train={})
    est = Estimator.load(path)
    assert "model" not in vars(est._source)
    env = generate(2)
    states = _states(env, 5, 2)
    fast = est(env, states)
    assert "model" not in vars(est._source)  # still no PyG model: the kernel ran
    assert np.abs(fast - est.naive(env, states)).max() <= 1e-4
