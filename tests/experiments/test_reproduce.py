"""``antplan reproduce --scale smoke`` end to end: data, model, evaluation, table and figures."""

import json

from antplan.cli import main
from antplan.experiments.reproduce import SCALES


def test_reproduce_smoke_end_to_end(tmp_path):
    out = tmp_path / "smoke"
    assert main(["reproduce", "--scale", "smoke", "-o", str(out), "--workers", "1"]) == 0
    report = out / "report"
    for name in ("table.md", "table.csv", "cost_by_index.png", "example.png", "summary.json"):
        assert (report / name).stat().st_size > 0, name
    summary = json.loads((report / "summary.json").read_text())
    planners = [e["planner"] for e in summary["table"]]
    assert planners == list(SCALES["smoke"].planners)
    scale = SCALES["smoke"]
    n_tasks = (scale.eval_envs[1] - scale.eval_envs[0]) * scale.sequences * scale.length
    assert all(e["tasks"] == n_tasks for e in summary["table"])
    assert summary["oracle_fraction"] is not None
    # resumable: a second run redoes nothing but the report
    model = out / "model.pt"
    stamp = model.stat().st_mtime_ns
    assert main(["reproduce", "--scale", "smoke", "-o", str(out), "--workers", "1"]) == 0
    assert model.stat().st_mtime_ns == stamp
    timings = json.loads((out / "timings.json").read_text())
    assert timings["train"] < 1.0 and timings["evaluate"] < 5.0
