"""Checkpoint round-trips of every training flag: a model trained with non-default options
(robot node, width, raw targets, batch size, learning rate, seed, ...) loads as exactly that
model, and its estimates equal the trained network's on graphs built with the same options."""

from dataclasses import asdict

import numpy as np
import pytest

from antplan.anticipation.labels import load_dataset
from antplan.learning.checkpoint import PATH_FIELDS, load_checkpoint
from antplan.learning.dataset import load_graphs
from antplan.learning.decisions import decision_quality
from antplan.learning.estimator import Estimator
from antplan.learning.train import TrainConfig, predict, train

FLAGS = [
    dict(robot_node=True, hidden=8, normalise_target=False, batch_size=5, lr=0.02, seed=7),
    dict(robot_node=False, hidden=12, normalise_target=True, batch_size=16, lr=0.005, seed=1),
]


@pytest.mark.parametrize("flags", FLAGS, ids=["robot-raw", "plain-normalised"])
def test_every_flag_survives_the_round_trip(tiny_data, tmp_path, flags):
    train_dir, val_dir = tiny_data
    cfg = TrainConfig(
        train=str(train_dir),
        val=str(val_dir),
        output=str(tmp_path / "m.pt"),
        epochs=2,
        decision_envs=1,
        decision_sequences=3,  # enough decisions for a wrong robot flag to move a figure
        decision_length=5,
        **flags,
    )
    report = train(cfg, log=lambda m: None)
    ck = load_checkpoint(cfg.output)
    want = {k: v for k, v in asdict(cfg).items() if k not in PATH_FIELDS}
    assert ck.train == {**want, "best_epoch": report["best_epoch"]}
    assert ck.robot is flags["robot_node"] and ck.domain == "blockworld"
    assert ck.model.config.hidden == flags["hidden"]
    tr, _ = load_graphs(train_dir, flags["robot_node"])
    scale = float(tr.y.mean()) if flags["normalise_target"] else 1.0
    assert ck.target_scale == pytest.approx(scale)

    est = Estimator.load(cfg.output)
    assert est.robot is flags["robot_node"] and est.target_scale == ck.target_scale
    val, _ = load_graphs(val_dir, flags["robot_node"])
    other, _ = load_graphs(val_dir, not flags["robot_node"])
    ref = predict(ck.model, val, ck.target_scale)
    labels = load_dataset(val_dir)
    got = np.concatenate([est(el.env, el.states) for el in labels])
    assert np.abs(got - ref).max() <= 1e-4 * np.abs(ref).max()
    wrong = predict(ck.model, other, ck.target_scale)  # the flag matters: the test could fail
    assert np.abs(wrong - ref).max() > 1e-2 * np.abs(ref).max()
    # the report's decision figures are those of the saved model, built with the same flags
    again = decision_quality(est, [labels[0].env], sequences=3, length=5)
    got = {k: v for k, v in report["decisions"].items() if k != "spearman_within_env"}
    assert got.keys() == again.keys() and got["notes"] == again["notes"]
    for key, value in again.items():
        if key != "notes":
            assert got[key] == pytest.approx(value, rel=1e-6, nan_ok=True), key
