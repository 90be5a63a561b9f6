"""Training options at their edges: a learning rate of 0 is refused naming the field, the robot
node and the cache folder reach the graphs that are trained on, the logged quality line is the
returned report in its own order, and the weights are those of Adam (fused kernel) on the MAE,
step for step, recomputed from PyG batches."""

import json
import math

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from antplan.core.errors import AntplanError
from antplan.learning.checkpoint import load_checkpoint
from antplan.learning.dataset import load_graphs
from antplan.learning.model import AntModel, ModelConfig
from antplan.learning.train import TrainConfig, predict, train


def _quiet(message):
    pass


def _config(tiny_data, tmp_path, **options) -> TrainConfig:
    """One epoch of a width-8 model on the tiny data, validated, without decision metrics."""
    train_dir, val_dir = tiny_data
    base = dict(epochs=1, hidden=8, decision_envs=0)
    return TrainConfig(
        train=str(train_dir), val=str(val_dir), output=str(tmp_path / "m.pt"), **base | options
    )


@pytest.mark.parametrize("lr", [0.0, -0.0])
def test_a_learning_rate_of_zero_is_refused(lr):
    with pytest.raises(AntplanError) as exc:
        TrainConfig(train="x", output="m.pt", lr=lr)
    assert str(exc.value) == f"train config: lr must be a positive number, got {lr}"


def _mae(model, graphs, scale):
    return float(np.abs(predict(model, graphs, scale) - graphs.y.numpy()).mean())


def test_a_negative_decision_weight_is_refused():
    with pytest.raises(AntplanError, match="decision_weight must be a number >= 0, got -1"):
        TrainConfig(train="x", output="m.pt", decision_weight=-1.0)


def test_an_unknown_decision_generator_is_refused_before_training(tiny_data, tmp_path):
    config = _config(tiny_data, tmp_path, decision_envs=1, decision_candidates="followup:1")
    with pytest.raises(AntplanError, match="candidate generator 'followup:1': expected one of"):
        train(config, log=_quiet)
    assert not (tmp_path / "m.pt").exists()


def test_robot_node_graphs_are_the_ones_validated(tiny_data, tmp_path):
    """With ``robot_node`` the reported validation MAE is that of the saved model on graphs
    with a robot node (on graphs without one it differs, if only in the fourth digit)."""
    val_dir = tiny_data[1]
    cfg = _config(tiny_data, tmp_path, robot_node=True)
    report = train(cfg, log=_quiet)
    ck = load_checkpoint(cfg.output)
    with_robot, _ = load_graphs(val_dir, True)
    without, _ = load_graphs(val_dir, False)
    on_robot = _mae(ck.model, with_robot, ck.target_scale)
    assert _mae(ck.model, without, ck.target_scale) != pytest.approx(on_robot, rel=1e-5)
    assert report["val"]["model"]["mae"] == pytest.approx(on_robot, rel=1e-9)


def test_graph_caches_go_to_cache_dir(tiny_data, tmp_path):
    """The graphs trained on (no robot node) are cached in ``cache_dir``: loading them again
    from there with the same options finds the cache."""
    train_dir, val_dir = tiny_data
    cache = tmp_path / "cache"
    cfg = _config(tiny_data, tmp_path, cache_dir=str(cache))
    train(cfg, log=_quiet)
    assert len(list(cache.glob("graphs-*.pt"))) == 2  # the training and the validation set
    for folder in (train_dir, val_dir):
        _, built = load_graphs(folder, False, cache)
        assert built is False, folder


def test_quality_line_is_the_report_in_its_order(tiny_data, tmp_path):
    cfg = _config(tiny_data, tmp_path)
    lines = []
    report = train(cfg, log=lines.append)
    quality = [line for line in lines if line.startswith("quality: ")]
    assert len(quality) == 1 and lines[-1] == quality[0]
    logged = json.loads(quality[0].removeprefix("quality: "))
    assert logged == report
    written = json.loads(cfg.sidecar(".quality.json").read_text())
    assert list(logged) == list(report) == list(written)  # time and size first, not sorted
    assert list(report)[0] == "train_seconds" and list(report) != sorted(report)


def _reference_weights(train_dir, seed, epochs, batch_size, lr, hidden):
    """The paper's training written out with PyG batches: MAE on V_AP / training mean, Adam."""
    tr, _ = load_graphs(train_dir)
    scale = math.fsum(tr.y.tolist()) / len(tr)
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    model = AntModel(ModelConfig(in_features=tr.x.shape[1], hidden=hidden, layers=3))
    opt = torch.optim.Adam(model.parameters(), lr=lr, fused=True)
    model.train()
    for _ in range(epochs):
        order = torch.randperm(len(tr), generator=gen)
        for start in range(0, len(tr), batch_size):
            idx = order[start : start + batch_size].tolist()
            b = Batch.from_data_list([tr[g] for g in idx])
            pred = model(b.x, b.edge_index, b.batch, len(idx))
            loss = (pred - (b.y / scale).float()).abs().mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
    return model.state_dict()


@pytest.mark.parametrize("engine", ["pyg", "native"])
def test_weights_are_adam_on_the_mae_step_for_step(tiny_data, tmp_path, engine):
    """The PyG engine gives the reference's bits; the native one the same weights up to float32
    rounding (46 steps; tests/learning/test_engine.py bounds it step by step)."""
    train_dir, _ = tiny_data
    cfg = TrainConfig(
        train=str(train_dir),
        output=str(tmp_path / "m.pt"),
        epochs=2,
        hidden=8,
        seed=5,
        engine=engine,
    )
    train(cfg, log=_quiet)
    got = load_checkpoint(cfg.output).model.state_dict()
    threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        want = _reference_weights(train_dir, 5, 2, cfg.batch_size, cfg.lr, 8)
    finally:
        torch.set_num_threads(threads)
    assert got.keys() == want.keys()
    for key, value in want.items():
        if engine == "pyg":
            assert torch.equal(got[key], value), key
        else:
            assert torch.allclose(got[key], value, rtol=0, atol=1e-6), key  # measured <= 9e-8
