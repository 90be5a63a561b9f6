"""Numerics (issue 11, class 5): a diverging training stops with one line and writes nothing;
no JSON output holds NaN or Infinity; evaluate refuses a model with non-finite weights."""

import json
import math

import numpy as np
import pytest
import torch

from antplan.cli import main
from antplan.core.errors import AntplanError
from antplan.learning.checkpoint import load_checkpoint, save_checkpoint
from antplan.learning.metrics import quality_report
from antplan.learning.train import TrainConfig, train
from markers import requires_native

pytestmark = requires_native


def strict_json(text: str):
    """json.loads that refuses the non-JSON constants NaN, Infinity and -Infinity."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("antplan: error:")]
    assert len(errors) == 1 and "Traceback" not in "\n".join(err), err
    return errors[0]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("numerics")
    for name, envs in (("train", "0:2"), ("test", "10000:10001")):
        args = ["datagen", "--envs", envs, "--states", "10", "--workers", "1", "-o"]
        assert main([*args, str(root / name)]) == 0
    return root


@pytest.mark.parametrize("lr", [1e30, 1e300])
def test_non_finite_loss_stops_training_and_writes_nothing(data, tmp_path, lr):
    cfg = TrainConfig(train=str(data / "train"), output=str(tmp_path / "m.pt"), epochs=2, lr=lr)
    with pytest.raises(AntplanError, match=r"training diverged: the loss is nan in epoch 1/2"):
        train(cfg, log=lambda msg: None)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("lr", ["inf", "nan", "-1"])
def test_cli_refuses_a_non_finite_learning_rate(data, tmp_path, capsys, lr):
    out = tmp_path / "m.pt"
    assert main(["train", str(data / "train"), "-o", str(out), "--lr", lr]) == 2
    assert "--lr" in one_error(capsys)
    assert not list(tmp_path.iterdir())
    with pytest.raises(AntplanError, match="lr must be a positive number"):
        TrainConfig(train="x", output=str(out), lr=float(lr))


def test_quality_report_is_strict_json_when_ratios_are_undefined():
    zeros = np.zeros(4)
    report = quality_report(zeros, zeros, np.array([0, 0, 1, 1]), 0.0)
    text = json.dumps(report, allow_nan=False)  # raises on NaN or Infinity
    assert strict_json(text)["model"]["relative_mae"] is None


def test_model_quality_json_is_strict_json(data, tmp_path, capsys):
    out = tmp_path / "m.pt"
    args = ["train", str(data / "train"), "--val", str(data / "test"), "-o", str(out)]
    assert main([*args, "--epochs", "1"]) == 0
    for name in ("m.quality.json", "m.config.json"):
        strict_json((tmp_path / name).read_text())
    capsys.readouterr()


def test_report_summary_is_strict_json_with_one_sequence(tmp_path):
    results, report = tmp_path / "results", tmp_path / "report"
    args = ["evaluate", "--envs", "20000:20001", "--sequences", "1", "--length", "2"]
    assert main([*args, "--policies", "myopic", "--workers", "1", "-o", str(results)]) == 0
    assert main(["report", str(results), "-o", str(report), "--no-example"]) == 0
    summary = strict_json((report / "summary.json").read_text())
    assert summary["table"][0]["ci95"] is None  # undefined for one sequence: null, not NaN


def test_evaluate_refuses_a_model_with_non_finite_weights(data, tmp_path, capsys):
    good = tmp_path / "good.pt"
    assert main(["train", str(data / "train"), "-o", str(good), "--epochs", "1"]) == 0
    ck = load_checkpoint(good)
    with torch.no_grad():
        next(ck.model.parameters()).view(-1)[0] = math.nan
    bad = tmp_path / "bad.pt"
    save_checkpoint(
        bad, ck.model, domain=ck.domain, target_scale=ck.target_scale, robot=ck.robot, train={}
    )
    capsys.readouterr()
    out = tmp_path / "results"
    args = ["evaluate", "--envs", "20000:20001", "--sequences", "1", "--length", "1"]
    assert main([*args, "--policies", "myopic,ap", "--model", str(bad), "-o", str(out)]) == 2
    line = one_error(capsys)
    assert "bad.pt" in line and "NaN or infinite" in line, line  # E's load check or ours
    assert not out.exists()
