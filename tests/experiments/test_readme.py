"""The README's and docs' results blocks are rendered from the committed run record."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.core.io import read_json, write_json_atomic
from antplan.experiments.evaluate import COLUMNS
from antplan.experiments.readme import (
    BLOCKS,
    block,
    make_record,
    render_docs,
    render_readme,
    replace_block,
    stale_blocks,
)
from antplan.experiments.report import json_finite, summarise

ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "docs" / "results" / "summary-paper.json"
SCRIPT = ROOT / "scripts" / "readme_results.py"


def test_readme_and_docs_blocks_match_the_committed_record():
    """Regenerate with ``python scripts/readme_results.py record runs/paper`` after a
    paper-scale ``antplan reproduce``, then ``python scripts/readme_results.py render``."""
    assert RECORD.is_file(), f"{RECORD} is missing: record a paper-scale run (see docstring)"
    assert stale_blocks(read_json(RECORD), ROOT) == []


def _smoke_run(folder: Path) -> Path:
    """A reproduce-like folder at smoke size (2 envs x 3 sequences x 4 tasks) with a summary
    of hand-made rows, so that the record and its blocks come from real report code."""
    rng = np.random.default_rng(0)
    cols = {k: [] for k in COLUMNS}
    for p in ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep"):
        for e in (20000, 20001):
            for s in range(3):
                for i in range(4):
                    prep = 3000 if "prep" in p and i == 0 else 0
                    row = (e, s, i, p, "A:red", int(rng.integers(200, 1800)), prep, 0.001, 0.0)
                    for k, v in zip(cols, (*row, int(rng.integers(1, 6)), False), strict=True):
                        cols[k].append(v)
    rows = {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }
    write_json_atomic(folder / "report" / "summary.json", json_finite(summarise(rows)))
    write_json_atomic(
        folder / "timings.json", {"datagen": 0.2, "train": 3.3, "evaluate": 0.2, "report": 0.8}
    )
    scale = {"name": "smoke", "eval_envs": [20000, 20002], "sequences": 3, "length": 4}
    write_json_atomic(folder / "scale.json", scale)
    quality = {
        "val": {
            "model": {"mae": 147.3, "spearman_within_env": 0.5},
            "mean_predictor": {"mae": 123.3},
        }
    }
    write_json_atomic(folder / "model.quality.json", quality)
    return folder


def _tree(root: Path) -> None:
    """README.md and docs/results.md with marker blocks (empty) around prose."""
    for name, (rel, _) in BLOCKS.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"# Title\n\nprose\n\n<!-- {name}:begin -->\n<!-- {name}:end -->\n\nmore\n")


def test_the_script_renders_blocks_that_then_check_clean_and_catch_a_change(tmp_path):
    run = _smoke_run(tmp_path / "run")
    record_path = tmp_path / "summary-paper.json"
    py = [sys.executable, str(SCRIPT)]
    done = subprocess.run(
        [*py, "record", str(run), "-o", str(record_path)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    record = read_json(record_path)
    assert record == make_record(run) and record_path.stat().st_size < 20_000
    root = tmp_path / "repo"
    _tree(root)
    check = [*py, "render", "--record", str(record_path), "--root", str(root)]
    assert subprocess.run([*check, "--check"], capture_output=True).returncode == 1  # empty blocks
    assert subprocess.run(check, capture_output=True).returncode == 0
    assert subprocess.run([*check, "--check"], capture_output=True).returncode == 0
    readme = (root / "README.md").read_text()
    assert readme.startswith("# Title\n\nprose\n\n<!-- results:begin -->\n") and readme.endswith(
        "\n\nmore\n"
    )
    assert block(readme, "results") == render_readme(record)
    # any figure changed in the record makes both blocks stale
    record["summary"]["table"][1]["avg_cost"] += 0.5
    assert stale_blocks(record, root) == ["README.md: results", "docs/results.md: results-table"]


def test_the_readme_block_states_the_record_s_figures(tmp_path):
    record = make_record(_smoke_run(tmp_path))
    by = {e["planner"]: e for e in record["summary"]["table"]}
    text = render_readme(record)
    for p in ("myopic", "ap", "prep-myopic"):
        assert (
            f"{by[p]['avg_cost']:.1f} [{by[p]['avg_cost_lo']:.1f}, {by[p]['avg_cost_hi']:.1f}]"
            in text
        )
    prep = by["prep-myopic"]
    assert f"{prep['net_improvement_pct']:.1f} % [{prep['net_improvement_lo']:.1f}, " in text
    assert f"{prep['late_improvement_pct']:.1f} %" in text
    assert f"Preparation costs {prep['prep_cost_per_sequence']:.0f} per sequence" in text
    assert "2 evaluation environments x 3 sequences x 4 tasks" in text and "tasks 3-4" in text
    assert "validation MAE 147.3 against 123.3" in text
    assert "95% CI (environments)" in render_docs(record)


def test_markers_must_be_there_once_and_in_order():
    text = "a\n<!-- results:begin -->\nold\n<!-- results:end -->\nb\n"
    assert block(text, "results") == "old\n"
    assert (
        replace_block(text, "results", "new\n")
        == "a\n<!-- results:begin -->\nnew\n<!-- results:end -->\nb\n"
    )
    for bad in ("a\n", text + text, "<!-- results:end -->\n<!-- results:begin -->\n"):
        with pytest.raises(AntplanError, match="README.md"):
            block(bad, "results", "README.md")


def test_a_missing_run_file_is_one_error_line(tmp_path):
    run = _smoke_run(tmp_path)
    (run / "timings.json").unlink()
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "record", str(run), "-o", str(tmp_path / "r.json")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and not (tmp_path / "r.json").exists()
    assert done.stderr.count("\n") == 1 and "timings.json: no such file" in done.stderr
