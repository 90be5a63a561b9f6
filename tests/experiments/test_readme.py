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
    RECORDS,
    block,
    make_record,
    record_key,
    render_docs,
    render_readme,
    replace_block,
    stale_blocks,
)
from antplan.experiments.report import (
    json_finite,
    published_figures,
    published_keys,
    summarise,
)

ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "docs" / "results" / "summary-paper.json"
SCRIPT = ROOT / "scripts" / "readme_results.py"


def test_readme_and_docs_blocks_match_the_committed_record():
    """Regenerate with ``python scripts/readme_results.py record runs/paper`` after a
    paper-scale ``antplan reproduce`` (and ``record runs/restaurant-paper`` after
    ``antplan reproduce --domain restaurant --scale paper -o runs/restaurant-paper``), then
    ``python scripts/readme_results.py render``. A record not committed yet (not the
    blockworld's) leaves its blocks unchecked."""
    assert RECORD.is_file(), f"{RECORD} is missing: record a paper-scale run (see docstring)"
    records = {k: read_json(ROOT / rel) for k, rel in RECORDS.items() if (ROOT / rel).is_file()}
    assert all(record_key(r) == k for k, r in records.items())
    assert stale_blocks(records, ROOT) == []


def _smoke_run(folder: Path, domain: str | None = None, length: int = 4) -> Path:
    """A reproduce-like folder at smoke size (2 envs x 3 sequences x ``length`` tasks) with a
    summary of hand-made rows, so that the record and its blocks come from real report code;
    ``domain``: the run's (its scale.json and published figures; None: the blockworld's)."""
    rng = np.random.default_rng(0)
    cols = {k: [] for k in COLUMNS}
    for p in ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep"):
        for e in (20000, 20001):
            for s in range(3):
                for i in range(length):
                    prep = 3000 if "prep" in p and i == 0 else 0
                    row = (e, s, i, p, "A:red", int(rng.integers(200, 1800)), prep, 0.001, 0.0)
                    for k, v in zip(cols, (*row, int(rng.integers(1, 6)), False), strict=True):
                        cols[k].append(v)
    rows = {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }
    if domain is None:
        summary = summarise(rows)
    else:  # as antplan report writes a domain's summary
        published = published_figures(domain)
        summary = {**summarise(rows, published), **published_keys(domain, published)}
    write_json_atomic(folder / "report" / "summary.json", json_finite(summary))
    write_json_atomic(
        folder / "timings.json", {"datagen": 0.2, "train": 3.3, "evaluate": 0.2, "report": 0.8}
    )
    scale = {"name": "smoke", "eval_envs": [20000, 20002], "sequences": 3, "length": length}
    if domain is not None:
        scale |= {"domain": domain, "candidates": "followup:1", "ap_weight": 5.0}
    write_json_atomic(folder / "scale.json", scale)
    write_json_atomic(folder / "model.config.json", {"epochs": 2, "hidden": 32})  # fields later
    quality = {
        "val": {
            "model": {"mae": 147.3, "spearman_within_env": 0.5},
            "mean_predictor": {"mae": 123.3},
        }
    }
    write_json_atomic(folder / "model.quality.json", quality)
    return folder


def _tree(root: Path) -> None:
    """README.md and the docs pages with their marker blocks (empty) around prose."""
    files: dict[str, list[str]] = {}
    for name, (_, rel, _) in BLOCKS.items():
        files.setdefault(rel, []).append(f"<!-- {name}:begin -->\n<!-- {name}:end -->\n")
    for rel, blocks in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("# Title\n\nprose\n\n" + "\nprose\n\n".join(blocks) + "\nmore\n")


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
    assert text.startswith("`antplan reproduce --scale smoke`: ") and "| paper |\n" in text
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
    assert "of `alg1` by plan cost + 1 x V" in text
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


def test_the_restaurant_block_states_the_record_s_figures_and_the_follow_up(tmp_path):
    record = make_record(_smoke_run(tmp_path, "restaurant", length=8))
    assert (
        record_key(record) == "restaurant-paper"
        and record_key(make_record(_smoke_run(tmp_path / "bw"))) == "paper"
    )
    summary = record["summary"]
    by = {e["planner"]: e for e in summary["table"]}
    text = render_readme(record)
    assert text.startswith("`antplan reproduce --domain restaurant --scale smoke`: ")
    assert "| last half | follow-up |\n" in text and "| paper |" not in text
    for p in ("myopic", "ap", "prep-ap"):
        assert (
            f"{by[p]['avg_cost']:.1f} [{by[p]['avg_cost_lo']:.1f}, {by[p]['avg_cost_hi']:.1f}]"
            in text
        )
    # the follow-up gives reductions only: shown alone, positive as "vs myopic" is
    rows = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert rows["| A.P."].endswith(" | 31.5 % |") and rows["| Prep + A.P."].endswith(" | 42.5 % |")
    assert rows["| N.L. Myopic"].endswith(" |  |")
    assert 'Column "follow-up": its reported cost reduction against myopic' in text
    assert f"Follow-up figures: {summary['published_source']}." in text
    assert summary["published_source"].startswith("Talukder")
    assert "8 tasks" in text and "tasks 5-8" in text and "As in the paper" not in text
    assert record["estimator"] == {"arch": "sage", "pool": "mean", "widths": None, "hidden": 32,
                                   "edge_features": False}  # fmt: skip
    assert (
        "A.P. chooses among the candidates of `followup:1` by plan cost + 5 x V (`ap_weight`; "
        "the oracles too); the estimator: SAGEConv (3 layers of width 32), mean pooling." in text
    )
    docs = render_docs(record)
    assert docs.startswith("`antplan reproduce --domain restaurant --scale smoke`: ")
    assert "| Follow-up avg cost | Follow-up improvement |" in docs


def test_blocks_whose_record_is_absent_are_skipped_until_it_is_there(tmp_path):
    root = tmp_path / "repo"
    _tree(root)
    write_json_atomic(root / RECORDS["paper"], make_record(_smoke_run(tmp_path / "bw")))
    py = [sys.executable, str(SCRIPT), "render", "--root", str(root)]
    done = subprocess.run(py, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "skipped restaurant-results, restaurant-results-table" in done.stdout
    assert block((root / "README.md").read_text(), "restaurant-results") == ""
    assert block((root / "README.md").read_text(), "results") != ""
    assert subprocess.run([*py, "--check"], capture_output=True).returncode == 0
    restaurant = make_record(_smoke_run(tmp_path / "rs", "restaurant", length=8))
    write_json_atomic(root / RECORDS["restaurant-paper"], restaurant)
    assert stale_blocks(restaurant, root) == [
        "README.md: restaurant-results",
        "docs/results-restaurant.md: restaurant-results-table",
    ]
    assert subprocess.run([*py, "--check"], capture_output=True).returncode == 1
    assert subprocess.run(py, capture_output=True).returncode == 0
    assert subprocess.run([*py, "--check"], capture_output=True).returncode == 0
    assert block((root / "README.md").read_text(), "restaurant-results") == render_readme(
        restaurant
    )


def test_check_compares_every_figure_and_artifact_but_not_the_timings(tmp_path):
    from antplan.experiments.readme import compare_records

    run = _smoke_run(tmp_path / "run")
    (run / "model.pt").write_bytes(b"weights")
    committed = make_record(run)
    assert "model.pt" in committed["artifacts"]
    fresh = make_record(run)
    fresh["timings"] = {k: v + 100.0 for k, v in fresh["timings"].items()}
    assert compare_records(committed, fresh) == []  # timings are not compared
    (run / "model.pt").write_bytes(b"other weights")
    fresh = make_record(run)
    fresh["summary"]["table"][1]["avg_cost"] += 0.5
    differ = compare_records(committed, fresh)
    assert len(differ) == 2
    assert differ[0].startswith("summary.table[ap].avg_cost: ")
    assert differ[1].startswith("artifacts.model.pt: ")
    old = {k: v for k, v in committed.items() if k != "artifacts"}  # a record made before them
    assert compare_records(old, fresh) == [differ[0]]


def test_the_check_command_exits_1_naming_what_differs(tmp_path):
    run = _smoke_run(tmp_path / "run")
    record = tmp_path / "record.json"
    write_json_atomic(record, make_record(run))
    ok = subprocess.run([sys.executable, str(SCRIPT), "check", str(run), "--record", str(record)],
                        capture_output=True, text=True)  # fmt: skip
    assert ok.returncode == 0 and "every figure and artifact agrees" in ok.stdout
    doc = read_json(record)
    doc["summary"]["table"][0]["avg_cost"] = -1.0
    write_json_atomic(record, doc)
    bad = subprocess.run([sys.executable, str(SCRIPT), "check", str(run), "--record", str(record)],
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 1
    assert "differs: summary.table[myopic].avg_cost: -1.0 -> " in bad.stdout
    assert "1 figure differs" in bad.stdout


def test_the_results_digest_ignores_the_timing_columns_only(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from antplan.experiments.readme import untimed_rows_digest

    def shard(name, cost, seconds):
        path = tmp_path / name
        path.parent.mkdir()
        columns = {"planner": ["ap", "myopic"], "cost": pa.array(cost, pa.int64())}
        columns |= {"seconds": pa.array(seconds), "prep_seconds": pa.array([0.0, 0.5])}
        pq.write_table(pa.table(columns), path)
        return path

    a = untimed_rows_digest([shard("a/env-1.parquet", [10, 12], [0.1, 0.2])])
    b = untimed_rows_digest([shard("b/env-1.parquet", [10, 12], [9.0, 7.0])])
    c = untimed_rows_digest([shard("c/env-1.parquet", [10, 13], [0.1, 0.2])])
    assert a == b != c
