"""What training reports, recomputed independently: the per-epoch validation MAE and the final
quality report are those of the validation set, and the training loss is the MAE (the paper's
loss), not a squared error."""

import csv

import numpy as np
import pytest
from scipy.stats import spearmanr

from antplan.learning.checkpoint import load_checkpoint
from antplan.learning.dataset import load_graphs
from antplan.learning.train import TrainConfig, predict, train


def _run(tmp_path, name, train_dir, val_dir, epochs, **kw):
    cfg = TrainConfig(
        train=str(train_dir),
        val=None if val_dir is None else str(val_dir),
        output=str(tmp_path / name / "m.pt"),
        epochs=epochs,
        hidden=8,
        seed=2,
        decision_envs=0,
        **kw,
    )
    report = train(cfg, log=lambda m: None)
    rows = list(csv.DictReader(open(cfg.sidecar(".curve.csv"))))
    return cfg, report, rows


def _mae(path, graphs):
    ck = load_checkpoint(path)
    return float(np.abs(predict(ck.model, graphs, ck.target_scale) - graphs.y.numpy()).mean())


def test_epoch_validation_mae_is_on_the_validation_set(tiny_data, tmp_path):
    """Epoch k's weights are those of a run of k epochs without validation (validation does not
    touch the training): their MAE on the validation graphs is the curve's val_mae of epoch k."""
    train_dir, val_dir = tiny_data
    val, _ = load_graphs(val_dir)
    tr, _ = load_graphs(train_dir)
    _, _, rows = _run(tmp_path, "val", train_dir, val_dir, 2)
    for k in (1, 2):
        cfg, _, _ = _run(tmp_path, f"e{k}", train_dir, None, k)
        on_val, on_train = _mae(cfg.output, val), _mae(cfg.output, tr)
        assert on_val != pytest.approx(on_train, rel=1e-3)  # the sets do give other numbers
        assert float(rows[k - 1]["val_mae"]) == pytest.approx(on_val, rel=1e-5)


def test_quality_report_is_recomputed_on_the_validation_set(tiny_data, tmp_path):
    train_dir, val_dir = tiny_data
    cfg, report, _ = _run(tmp_path, "q", train_dir, val_dir, 2)
    val, _ = load_graphs(val_dir)
    tr, _ = load_graphs(train_dir)
    ck = load_checkpoint(cfg.output)
    pred = predict(ck.model, val, ck.target_scale)
    y, env = val.y.numpy().astype(float), val.env_seed.numpy()
    train_mean = float(tr.y.numpy().mean())
    q = report["val"]
    assert q["states"] == len(y) == 60 and q["environments"] == 2
    assert q["mean_v_ap"] == pytest.approx(y.mean())
    mae = np.abs(pred - y).mean()
    assert q["model"]["mae"] == pytest.approx(mae, rel=1e-6)
    assert q["model"]["relative_mae"] == pytest.approx(mae / y.mean(), rel=1e-6)
    rhos = [spearmanr(pred[env == e], y[env == e]).statistic for e in np.unique(env)]
    assert q["model"]["spearman_within_env"] == pytest.approx(np.mean(rhos), rel=1e-6)
    assert q["mean_predictor"]["mae"] == pytest.approx(np.abs(train_mean - y).mean(), rel=1e-9)
    assert report["train_mean_v_ap"] == pytest.approx(train_mean)
    assert abs(y.mean() - train_mean) > 1  # the training set would give other numbers


@pytest.mark.parametrize("engine", ["native", "pyg"])
def test_training_loss_is_the_mae(tiny_data, tmp_path, engine):
    """A learning rate of 1e-12 leaves the initial weights as they are, so epoch 1's train_mae
    is the MAE of the saved model on the training graphs (in cost units); the squared error of
    the same predictions is a very different number."""
    train_dir, _ = tiny_data
    cfg, _, rows = _run(tmp_path, "loss", train_dir, None, 1, lr=1e-12, engine=engine)
    tr, _ = load_graphs(train_dir)
    ck = load_checkpoint(cfg.output)
    pred, y = predict(ck.model, tr, ck.target_scale), tr.y.numpy().astype(float)
    mae = np.abs(pred - y).mean()
    mse = ck.target_scale * np.square((pred - y) / ck.target_scale).mean()
    assert abs(mse - mae) > 0.05 * mae
    assert float(rows[0]["train_mae"]) == pytest.approx(mae, rel=1e-4)


def test_ties_keep_the_earliest_epoch():
    import torch

    from antplan.learning.model import AntModel, ModelConfig
    from antplan.learning.train import _Best

    models = []
    for seed in (0, 1, 2):
        torch.manual_seed(seed)
        models.append(AntModel(ModelConfig(in_features=4, hidden=3)))

    def never():
        raise AssertionError("weights copied for an epoch that is not kept")

    best = _Best()
    best.offer(1, 0.5, models[0].state_dict)
    best.offer(2, 0.5, never)  # a tie: the earlier epoch stays
    best.offer(3, float("nan"), never)  # not finite: never kept
    target = AntModel(ModelConfig(in_features=4, hidden=3))
    assert best.restore(target) == 1
    assert all(torch.equal(v, models[0].state_dict()[k]) for k, v in target.state_dict().items())
