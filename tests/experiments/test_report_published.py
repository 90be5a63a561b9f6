"""The published figures beside ours come from the domain (``Domain.published``)."""

from types import SimpleNamespace

import numpy as np
import pytest

from antplan.core.io import read_json
from antplan.experiments import report
from antplan.experiments.evaluate import COLUMNS
from antplan.experiments.report import (
    TABLE_HEADER,
    published_entry,
    published_keys,
    summarise,
    table_csv,
    table_markdown,
)

POLICIES = ("myopic", "ap", "prep-myopic", "prep-ap")
OLD_HEADER = (
    "| Approach | Envs | Sequences | Avg cost / task | 95% CI | Improvement vs myopic | "
    "95% CI (environments) | 95% CI (sequences only) | Myopic on the same sequences | "
    "Paper avg cost | Paper improvement | Prep cost / seq | Improvement net of prep | "
    "Improvement, last half | Candidates / task | Not myopic's choice | Time / task |"
)


def _rows():
    """Two environments x two sequences x three tasks of every policy in POLICIES."""
    cols = {k: [] for k in COLUMNS}
    rng = np.random.default_rng(0)
    for p in POLICIES:
        for e in (1, 2):
            for s in (0, 1):
                for i in range(3):
                    cost = int(rng.integers(100, 900))
                    values = (e, s, i, p, "A:red", cost, 0, 0.01, 0.0, 1, False)
                    for k, v in zip(cols, values, strict=True):
                        cols[k].append(v)
    return {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }


def _figures(summary):
    return {
        e["planner"]: (e["paper_avg_cost"], e["paper_improvement_pct"]) for e in summary["table"]
    }


def test_the_blockworld_shows_the_papers_table_i_as_before():
    want = {
        "myopic": (827.8, None),
        "ap": (785.1, 5.2),
        "prep-myopic": (779.0, 5.9),
        "prep-ap": (735.9, 11.1),
    }
    rows = _rows()
    assert _figures(summarise(rows)) == want  # the default: the default domain's figures
    assert _figures(summarise(rows, "blockworld")) == want
    assert TABLE_HEADER == OLD_HEADER
    md = table_markdown(summarise(rows))
    assert md.startswith(OLD_HEADER + "\n") and "figures:" not in md
    assert "| 785.1 | 5.2 % |" in md
    assert "paper_avg_cost,paper_improvement_pct" in table_csv(summarise(rows))
    assert published_keys("blockworld", report.published_figures("blockworld")) == {}


def test_the_restaurant_shows_the_follow_ups_reductions_under_its_label():
    rows = _rows()
    s = summarise(rows, "restaurant")
    assert _figures(s) == {
        "myopic": (None, None),
        "ap": (None, 31.5),
        "prep-myopic": (None, None),
        "prep-ap": (None, 42.5),
    }
    keys = published_keys("restaurant", report.published_figures("restaurant"))
    assert keys["published_label"] == "Follow-up" and "ICRA 2025" in keys["published_source"]
    md = table_markdown({**s, **keys})
    assert "| Follow-up avg cost | Follow-up improvement |" in md and "Paper" not in md
    ap_row = next(line for line in md.splitlines() if line.startswith("| A.P. |"))
    assert "|  | 31.5 % |" in ap_row
    assert f"Follow-up figures: {keys['published_source']}." in md


def test_improvements_are_derived_from_average_costs_only_when_absent():
    both = {"avg_cost": {"myopic": 200.0, "ap": 150.0}, "improvement_pct": {"ap": 30.0}}
    assert published_entry(both, "ap") == {"paper_avg_cost": 150.0, "paper_improvement_pct": 30.0}
    derived = {"avg_cost": {"myopic": 200.0, "ap": 150.0}}
    assert published_entry(derived, "ap")["paper_improvement_pct"] == 25.0
    assert published_entry(derived, "myopic") == {
        "paper_avg_cost": 200.0,
        "paper_improvement_pct": None,
    }
    assert published_entry(derived, "prep-ap") == {
        "paper_avg_cost": None,
        "paper_improvement_pct": None,
    }


def test_a_domain_without_published_figures_leaves_the_columns_empty(monkeypatch):
    monkeypatch.setattr(report, "get_domain", lambda name: SimpleNamespace(name=name))
    rows = _rows()
    for s in (summarise(rows, "fake"), summarise(rows, None)):
        assert set(_figures(s).values()) == {(None, None)}
    assert published_keys("fake", report.published_figures("fake")) == {}
    assert "| Paper avg cost | Paper improvement |" in table_markdown(summarise(rows, "fake"))


@pytest.mark.parametrize("domain", ["blockworld", "restaurant"])
def test_write_report_reads_the_domain_of_the_results(tmp_path, monkeypatch, domain):
    from antplan.experiments import evaluate

    rows = _rows()
    monkeypatch.setattr(evaluate, "load_rows", lambda folder: rows)
    cfg = SimpleNamespace(domain=domain, model=None)
    monkeypatch.setattr(evaluate, "load_config", lambda folder: cfg)
    monkeypatch.setattr(report, "cost_by_index_png", lambda rows, path: None)  # not tested here
    summary = report.write_report(tmp_path / "results", tmp_path / "out", example=False)
    on_disk = read_json(tmp_path / "out" / "summary.json")
    md = (tmp_path / "out" / "table.md").read_text()
    if domain == "blockworld":
        assert "published_source" not in on_disk and "published_label" not in on_disk
        assert OLD_HEADER in md
    else:
        assert on_disk["published_label"] == "Follow-up" and on_disk["published_source"]
        assert "Follow-up improvement" in md
    assert on_disk["table"][1]["paper_improvement_pct"] == (5.2 if domain == "blockworld" else 31.5)
    assert summary["example"] is None
