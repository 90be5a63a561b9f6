"""``antplan reproduce --scale smoke`` end to end: data, model, evaluation, table and figures."""

import json
import subprocess
import sys

import pytest

from antplan.cli import main
from antplan.experiments.reproduce import SCALES

LIBRARY_RUN = """
import sys
from antplan.experiments.reproduce import SCALES, reproduce
reproduce(SCALES["smoke"], sys.argv[1], workers=1)
print(sorted(m for m in sys.modules if m.startswith(("antplan.commands", "antplan.cli"))))
"""


@pytest.mark.reproduce
def test_reproduce_smoke_end_to_end(tmp_path):
    """The library runs the whole pipeline without the command line (no ``antplan.commands``
    module is imported); the command then resumes it."""
    out = tmp_path / "smoke"
    run = subprocess.run(
        [sys.executable, "-c", LIBRARY_RUN, str(out)], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]", run.stdout
    report = out / "report"
    for name in ("table.md", "table.csv", "cost_by_index.png", "example.png", "summary.json"):
        assert (report / name).stat().st_size > 0, name
    summary = json.loads((report / "summary.json").read_text())
    planners = [e["planner"] for e in summary["table"]]
    assert planners == list(SCALES["smoke"].policies)
    scale = SCALES["smoke"]
    n_tasks = (scale.eval_envs[1] - scale.eval_envs[0]) * scale.sequences * scale.length
    assert all(e["tasks"] == n_tasks for e in summary["table"])
    assert summary["oracle_fraction"] is not None
    # resumable: a second run redoes nothing but the report
    done = [
        out / "model.pt",
        *sorted(out.glob("data/*/shards/*")),
        *sorted(out.glob("results/shards/*")),
    ]
    stamps = [p.stat().st_mtime_ns for p in done]
    assert main(["reproduce", "--scale", "smoke", "-o", str(out), "--workers", "1"]) == 0
    assert [p.stat().st_mtime_ns for p in done] == stamps
