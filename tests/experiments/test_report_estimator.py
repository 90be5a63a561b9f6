"""The estimator's decision-level quality under Table I (issue 10)."""

import json
from types import SimpleNamespace

from antplan.experiments import evaluate, report

QUALITY = {
    "best_epoch": 7,
    "decisions": {
        "environments": 16,
        "multi_candidate_decisions": 412,
        "top1": 0.8912,
        "myopic_top1": 0.8,
        "regret": 3.26,
        "myopic_regret": 8.125,
        "regret_ratio": 0.4,
        "spearman_within_decision_v_ap": 0.55,
        "spearman_within_env": 0.64,
    },
}


def test_the_line_names_the_figures_of_the_model_s_quality_file(tmp_path, monkeypatch):
    model = tmp_path / "model.pt"
    (tmp_path / "model.quality.json").write_text(json.dumps(QUALITY))
    monkeypatch.setattr(evaluate, "load_config", lambda _: SimpleNamespace(model=str(model)))
    q = report.estimator_quality(tmp_path / "results")
    assert q["best_epoch"] == 7 and q["top1"] == 0.8912
    line = report.estimator_sentence(q)
    expected = ["16 environments", "412 decisions", "89 %", "(myopic 80 %)", "regret 3.3"]
    expected += ["against 8.1", "ratio 0.40", "Spearman 0.55", "Spearman 0.64", "epoch 7"]
    for text in expected:
        assert text in line, text
    table = {"table": [], "oracle_fraction": None}
    assert "Estimator decisions" not in report.table_markdown(table)
    assert line in report.table_markdown({**table, "estimator": q})


def test_no_model_or_no_decisions_gives_no_line(tmp_path, monkeypatch):
    monkeypatch.setattr(evaluate, "load_config", lambda _: SimpleNamespace(model=None))
    assert report.estimator_quality(tmp_path) is None
    model = tmp_path / "m.pt"
    monkeypatch.setattr(evaluate, "load_config", lambda _: SimpleNamespace(model=str(model)))
    assert report.estimator_quality(tmp_path) is None  # no quality file
    (tmp_path / "m.quality.json").write_text(json.dumps({"best_epoch": 3}))
    assert report.estimator_quality(tmp_path) is None  # an older file without decisions


def test_figures_a_quality_file_leaves_out_read_n_a():
    """decisions writes None for a ratio without myopic regret and for a Spearman without
    ranks: those read n/a, the others stay as they are."""
    q = {**QUALITY["decisions"], "best_epoch": 2, "regret_ratio": None}
    q["spearman_within_decision_v_ap"] = q["spearman_within_env"] = None
    line = report.estimator_sentence(q)
    assert "(ratio n/a), within-decision Spearman n/a of V_AP, " in line
    assert line.endswith("within-environment Spearman n/a; weights of epoch 2.")
    assert f"mean regret {q['regret']:.1f} against {q['myopic_regret']:.1f} for " in line
