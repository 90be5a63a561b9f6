"""Training (paper V-C defaults) on tiny data: the loss drops below the mean predictor's, the
outputs exist, the run is deterministic, checkpoints round-trip, and a corrupted or
schema-mismatched checkpoint gives a one-line error."""

import csv
import json

import numpy as np
import pytest
import torch

from antplan.cli import main
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.learning.checkpoint import load_checkpoint
from antplan.learning.dataset import load_graphs
from antplan.learning.estimator import Estimator
from antplan.learning.train import TrainConfig, _write_curve, predict, train


@pytest.fixture(scope="module")
def trained(tiny_data, tmp_path_factory):
    train_dir, val_dir = tiny_data
    out = tmp_path_factory.mktemp("run") / "model.pt"
    cfg = TrainConfig(
        train=str(train_dir),
        val=str(val_dir),
        output=str(out),
        epochs=4,
        hidden=16,
        lr=0.01,
        seed=3,
    )
    report = train(cfg, log=lambda m: None)
    return cfg, report


def test_training_beats_the_mean_predictor(trained, tiny_data):
    cfg, report = trained
    rows = list(csv.DictReader(open(cfg.sidecar(".curve.csv"))))
    assert [int(r["epoch"]) for r in rows] == [1, 2, 3, 4]
    gs, built = load_graphs(cfg.train)
    assert not built  # cached by the training run
    y = gs.y.numpy()
    base = np.abs(y - y.mean()).mean()
    est = Estimator.load(cfg.output)
    pred = predict(est.model, gs, est.target_scale)
    assert np.abs(pred - y).mean() < base  # training loss below the mean predictor's
    assert float(rows[-1]["train_mae"]) < base
    val = report["val"]
    assert val["model"]["mae"] > 0 and val["mean_predictor"]["spearman_within_env"] is None
    assert -1 <= val["model"]["spearman_within_env"] <= 1
    assert json.loads(cfg.sidecar(".quality.json").read_text()) == json.loads(json.dumps(report))
    assert json.loads(cfg.sidecar(".config.json").read_text())["hidden"] == 16
    assert cfg.sidecar(".curve.png").read_bytes()[:4] == b"\x89PNG"


def test_checkpoint_round_trip(trained, tiny_data):
    cfg, _ = trained
    _, val_dir = tiny_data
    gs, _ = load_graphs(val_dir)
    est = Estimator.load(cfg.output)
    data = torch.load(cfg.output, weights_only=True)
    assert data["train"]["seed"] == 3 and data["model"]["hidden"] == 16
    from antplan.anticipation.labels import load_dataset

    labels = load_dataset(val_dir)
    fast = np.concatenate([est(el.env, el.states) for el in labels])
    ref = predict(est.model, gs, est.target_scale)
    assert np.abs(fast - ref).max() <= 1e-4 * np.abs(ref).max()
    est2 = Estimator.load(cfg.output)
    assert np.array_equal(est2(labels[0].env, labels[0].states), fast[: len(labels[0])])


def test_same_seed_same_weights(tiny_data, tmp_path):
    train_dir, _ = tiny_data
    sd = []
    for name in ("a", "b"):
        cfg = TrainConfig(
            train=str(train_dir), output=str(tmp_path / name / "m.pt"), epochs=1, hidden=8, seed=5
        )
        train(cfg, log=lambda m: None)
        sd.append(torch.load(cfg.output, weights_only=True)["state_dict"])
    assert all(torch.equal(sd[0][k], sd[1][k]) for k in sd[0])


@pytest.mark.parametrize("engine", ["native", "pyg"])
def test_the_same_run_writes_the_same_bytes(tiny_data, tmp_path, engine):
    """Two runs of one config (into two folders): the checkpoint, the curve (figure included)
    and the quality report are the same bytes, but for the wall-clock fields (the curve's
    seconds column and the report's train_seconds)."""
    train_dir, val_dir = tiny_data
    outputs = []
    for name in ("a", "b"):
        cfg = TrainConfig(
            train=str(train_dir),
            val=str(val_dir),
            output=str(tmp_path / name / "model.pt"),
            epochs=2,
            hidden=8,
            seed=4,
            decision_envs=1,
            decision_sequences=2,
            engine=engine,
        )
        train(cfg, log=lambda m: None)
        curve = [r[:3] for r in csv.reader(open(cfg.sidecar(".curve.csv")))]
        quality = json.loads(cfg.sidecar(".quality.json").read_text())
        assert quality.pop("train_seconds") > 0 and curve[0] == ["epoch", "train_mae", "val_mae"]
        files = [open(f, "rb").read() for f in (cfg.output, cfg.sidecar(".curve.png"))]
        outputs.append((files, curve, quality))
        assert json.loads(cfg.sidecar(".config.json").read_text()).get("engine", "pyg") == engine
    assert outputs[0] == outputs[1]


def test_corrupted_checkpoint_is_a_one_line_error(tmp_path, trained):
    cfg, _ = trained
    bad = tmp_path / "bad.pt"
    raw = open(cfg.output, "rb").read()
    bad.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(AntplanError) as e:
        Estimator.load(bad)
    assert "\n" not in str(e.value) and "bad.pt" in str(e.value)
    with pytest.raises(AntplanError, match="no such checkpoint"):
        Estimator.load(tmp_path / "missing.pt")


def test_schema_mismatch_is_a_one_line_error(tmp_path, trained, monkeypatch):
    cfg, _ = trained
    data = torch.load(cfg.output, weights_only=True)
    data["feature_schema_version"] = 999
    path = tmp_path / "old.pt"
    torch.save(data, path)
    with pytest.raises(AntplanError) as e:
        Estimator.load(path)
    msg = str(e.value)
    assert "\n" not in msg and "schema 999" in msg and "retrain" in msg
    # and the other way round: this antplan moved on
    monkeypatch.setattr(get_domain("blockworld").graph, "feature_schema_version", 2)
    with pytest.raises(AntplanError, match="schema"):
        Estimator.load(cfg.output)


def test_cli_train_and_bad_input(tiny_data, tmp_path, capsys):
    train_dir, val_dir = tiny_data
    out = tmp_path / "cli" / "model.pt"
    assert (
        main(
            [
                "train",
                str(train_dir),
                "--val",
                str(val_dir),
                "-o",
                str(out),
                "--epochs",
                "1",
                "--hidden",
                "8",
            ]
        )
        == 0
    )
    assert out.is_file() and (tmp_path / "cli" / "model.quality.json").is_file()
    assert main(["train", str(tmp_path / "nope"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("antplan: error:") and "nope" in err


@pytest.mark.parametrize("engine", ["native", "pyg"])
def test_cli_engine_reaches_the_training_record(tiny_data, tmp_path, engine):
    train_dir, _ = tiny_data
    out = tmp_path / "model.pt"
    args = ["train", str(train_dir), "-o", str(out), "--epochs", "1", "--hidden", "8"]
    assert main([*args, "--engine", engine]) == 0
    assert load_checkpoint(out).train["engine"] == engine


def test_cli_refuses_an_unknown_engine(tiny_data, tmp_path, capsys):
    out = tmp_path / "model.pt"
    with pytest.raises(SystemExit) as exc:  # argparse's choices
        main(["train", str(tiny_data[0]), "-o", str(out), "--engine", "jax"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("antplan: error:") and "--engine" in err[0]
    assert not out.exists()
    with pytest.raises(AntplanError, match="engine must be one of"):
        TrainConfig(train="t", output="m.pt", engine="jax")
    assert TrainConfig(train="t", output="m.pt", arch="transformer").engine == "pyg"


def test_library_messages_go_to_log_or_logging(tiny_data, tmp_path, capsys, caplog):
    train_dir, _ = tiny_data
    seen = []

    def progress(steps, desc):
        seen.append((desc, len(steps)))
        return steps

    cfg = TrainConfig(train=str(train_dir), output=str(tmp_path / "m.pt"), epochs=2, hidden=8)
    with caplog.at_level("INFO", logger="antplan.learning.train"):
        train(cfg, progress=progress)
    assert capsys.readouterr().out == ""  # nothing printed by the library
    messages = [r.getMessage() for r in caplog.records if r.name == "antplan.learning.train"]
    assert messages[0].startswith("train: 180 graphs") and messages[-1].startswith("quality: ")
    assert any(m.startswith("mean predictor (") and " train MAE " in m for m in messages)
    assert seen == [("epoch 1/2", 23), ("epoch 2/2", 23)]  # 180 graphs in batches of 8


def test_the_best_validation_epoch_is_kept_and_recorded(tiny_data, tmp_path):
    """On a run whose last epoch is not its best, the checkpoint holds the best epoch's weights
    (equal to a run stopped there) and says which epoch it was; the quality report is theirs,
    on the validation set."""
    train_dir, val_dir = tiny_data
    common = dict(train=str(train_dir), val=str(val_dir), hidden=8, lr=0.01, seed=3)
    cfg = TrainConfig(output=str(tmp_path / "a" / "m.pt"), epochs=4, **common)
    report = train(cfg, log=lambda m: None)
    val_mae = [float(r["val_mae"]) for r in csv.DictReader(open(cfg.sidecar(".curve.csv")))]
    best = int(np.argmin(val_mae)) + 1
    assert best != 4, val_mae  # the scenario this test is about
    assert report["best_epoch"] == best and report["epochs"] == 4
    data = torch.load(cfg.output, weights_only=True)
    assert data["train"]["best_epoch"] == best
    assert "best_epoch" not in json.loads(cfg.sidecar(".config.json").read_text())
    stopped = TrainConfig(
        output=str(tmp_path / "b" / "m.pt"), epochs=best, decision_envs=0, **common
    )
    train(stopped, log=lambda m: None)
    ref = torch.load(stopped.output, weights_only=True)["state_dict"]
    assert all(torch.equal(data["state_dict"][k], ref[k]) for k in ref)
    gs, _ = load_graphs(val_dir)
    est = Estimator.load(cfg.output)
    mae = float(np.abs(predict(est.model, gs, est.target_scale) - gs.y.numpy()).mean())
    assert report["val"]["states"] == 60 and report["val"]["model"]["mae"] == pytest.approx(mae)
    assert mae == pytest.approx(val_mae[best - 1], rel=1e-5)
    dec = report["decisions"]
    assert dec["environments"] == 2 and dec["decisions"] == 2 * 5 * 10
    assert dec["spearman_within_env"] == report["val"]["model"]["spearman_within_env"]


def test_without_validation_the_last_epoch_is_kept(tiny_data, tmp_path):
    train_dir, _ = tiny_data
    cfg = TrainConfig(train=str(train_dir), output=str(tmp_path / "m.pt"), epochs=2, hidden=8)
    report = train(cfg, log=lambda m: None)
    assert report["best_epoch"] == 2 and report["epoch_selection"] == "last epoch"
    assert "decisions" not in report and "val" not in report
    with pytest.raises(AntplanError, match="decision_envs"):
        TrainConfig(train="x", output="y", decision_envs=-1)


def test_train_seconds_cover_the_epochs(trained):
    """The run's time includes every epoch's training pass (the curve's seconds)."""
    cfg, report = trained
    rows = list(csv.DictReader(open(cfg.sidecar(".curve.csv"))))
    assert len(rows) == cfg.epochs
    assert report["train_seconds"] >= 0.999 * sum(float(r["seconds"]) for r in rows) > 0


@pytest.mark.parametrize("name", ["epochs", "batch_size", "hidden", "threads"])
def test_train_config_sizes_name_the_field_and_the_value(name):
    TrainConfig(train="t", output="m.pt", **{name: 1})  # the boundary
    with pytest.raises(AntplanError) as exc:
        TrainConfig(train="t", output="m.pt", **{name: 0})
    assert str(exc.value) == f"train config: {name} must be at least 1, got 0"


def test_the_curve_png_draws_the_csv_numbers(tmp_path, monkeypatch):
    """The learning-curve figure plots each epoch's training and validation MAE, labelled
    with what is measured and in which units."""
    import matplotlib.pyplot as plt

    drawn = []
    monkeypatch.setattr(plt, "close", drawn.append)  # keep the figure to look at it
    cfg = TrainConfig(train="t", output=str(tmp_path / "m.pt"))
    rows = [
        {"epoch": 1, "train_mae": 5.0, "val_mae": 6.0, "seconds": 0.1},
        {"epoch": 2, "train_mae": 4.0, "val_mae": 5.5, "seconds": 0.2},
    ]
    _write_curve(cfg, rows)
    (ax,) = drawn[0].axes
    lines = {ln.get_label(): (list(ln.get_xdata()), list(ln.get_ydata())) for ln in ax.lines}
    assert lines == {"train": ([1, 2], [5.0, 4.0]), "validation": ([1, 2], [6.0, 5.5])}
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("epoch", "MAE of V_AP (cost units)")
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["train", "validation"]
    assert cfg.sidecar(".curve.png").read_bytes()[:4] == b"\x89PNG"
