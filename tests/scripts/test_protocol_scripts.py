"""scripts/protocol_differences.py and scripts/compare_deciders.py on a restaurant smoke run:
the figures are the report's own statistics of their arms, a model compared with itself
differs by nothing, and bad input is one error line."""

import json
import shutil
import sys
from pathlib import Path

import pytest

from antplan.experiments.reproduce import reproduce, scale_for

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

import compare_deciders  # noqa: E402
import protocol_differences  # noqa: E402


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("r") / "run"
    reproduce(scale_for("smoke", "restaurant"), out, workers=1, domain="restaurant")
    return out


def test_the_arms_and_their_figures(run, tmp_path, capsys):
    out = tmp_path / "proto"
    args = [str(run), "-o", str(out), "--envs", "2", "--sequences", "1", "--workers", "1"]
    assert protocol_differences.main(args) == 0
    m = json.loads((out / "protocol.json").read_text())
    assert m["maps"] == {"train": 2, "held_out": 2} and m["sequences_per_map"] == 1
    tv = m["training_vs_held_out"]
    diff = tv["ap_gain_training_maps"]["point"] - tv["ap_gain_held_out_maps"]["point"]
    assert tv["difference"]["point"] == pytest.approx(diff)
    sm = m["satisficing_myopic"]
    assert sm["ap_gain_over_optimal_myopic"] == tv["ap_gain_held_out_maps"]
    assert sm["myopic_excess_over_optimal"]["point"] >= 0  # optimal myopic is never dearer
    assert (out / "protocol.md").read_text() in capsys.readouterr().out
    for arm in ("held", "train", "weighted"):
        assert (out / arm / "config.json").is_file()


def test_a_model_against_itself_and_bad_input(run, tmp_path, capsys):
    twin = tmp_path / "twin.pt"
    shutil.copy(run / "model.pt", twin)
    args = [str(run / "data" / "test"), str(run / "model.pt"), str(twin), "--envs", "1"]
    args += ["--sequences", "1", "--length", "4", "--candidates", "followup:1", "--weight", "5"]
    assert compare_deciders.main(args) == 0
    d = json.loads(capsys.readouterr().out)
    first, second = (d["models"][k] for k in (str(run / "model.pt"), str(twin)))
    assert first["regret"] == second["regret"] and second["regret_minus_first"]["point"] == 0
    assert protocol_differences.main([str(run), "-o", str(tmp_path / "p"), "--envs", "1"]) == 2
    assert capsys.readouterr().err.startswith("antplan: error: --envs 1")
