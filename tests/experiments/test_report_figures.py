"""The report's Fig. 5 (panels, their layout and axis labels follow the data), Table I's
net-of-preparation column and heading, the example's choice without a comparison, and the
warning of a damaged estimator quality file."""

import logging
from types import SimpleNamespace

import pytest

from antplan.core.errors import AntplanError
from antplan.core.io import read_json
from antplan.experiments import report
from report_helpers import result_rows

_rows = result_rows


def _drawn(monkeypatch, rows, path):
    """The matplotlib figure :func:`report.cost_by_index_png` draws (kept to look at)."""
    import matplotlib.figure

    made = []

    class Kept(matplotlib.figure.Figure):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(matplotlib.figure, "Figure", Kept)
    report.cost_by_index_png(rows, path)
    assert path.read_bytes()[:4] == b"\x89PNG"
    (fig,) = made
    return fig


def _seqs(envs, base):
    return {(e, s): [base + e, base + 2 * s, base] for e in range(envs) for s in range(2)}


def test_one_panel_fills_the_figure_when_every_planner_ran_everywhere(monkeypatch, tmp_path):
    rows = _rows({"myopic": _seqs(2, 10), "ap": _seqs(2, 8)})
    fig = _drawn(monkeypatch, rows, tmp_path / "f.png")
    (ax,) = fig.axes
    assert ax.get_subplotspec().get_geometry() == (1, 1, 0, 0)
    assert fig.get_size_inches()[0] == pytest.approx(6.4)  # one panel's width
    assert (ax.get_xlabel(), ax.get_ylabel()) == (
        "task index in the sequence",
        "average cost of the task",
    )
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        report.LABELS["myopic"],
        report.LABELS["ap"],
    ]
    assert ax.get_title().startswith("2 environments, 4 sequences")


def test_oracles_on_a_subset_get_a_second_panel_beside_the_first(monkeypatch, tmp_path):
    oracle = {k: v for k, v in _seqs(2, 5).items() if k[0] == 0}  # environment 0 only
    rows = _rows({"myopic": _seqs(2, 10), "oracle-ap": oracle})
    fig = _drawn(monkeypatch, rows, tmp_path / "f.png")
    left, right = fig.axes
    assert fig.get_size_inches()[0] == pytest.approx(2 * 6.4)
    assert left.get_subplotspec().get_geometry() == (1, 2, 0, 0)
    assert right.get_subplotspec().get_geometry() == (1, 2, 1, 1)
    # side by side, the right half of the figure the second panel's
    assert left.get_position().x1 < 0.5 < right.get_position().x0
    assert right.get_position().x1 > 0.75
    assert [ln.get_label() for ln in left.get_lines()] == [report.LABELS["myopic"]]
    assert len(right.get_lines()) == 2 and right.get_title().startswith("the 1 environments")
    for ax in (left, right):
        assert ax.get_ylabel() == "average cost of the task"


def _cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def test_the_net_of_preparation_column_shows_the_net_improvement_or_nothing():
    """Myopic 300 + 300 per two sequences; prep-myopic 200 + 200 after preparing for 50 + 50:
    net 100 (1 - (400 + 100) / 600) = 16.7 %; myopic itself has no improvement: an empty cell."""
    myopic = {(0, 0): [100, 200], (1, 0): [150, 150]}
    prepped = {(0, 0): [50, 150], (1, 0): [100, 100]}
    prep = {"prep-myopic": {(0, 0): 50, (1, 0): 50}}
    summary = report.summarise(_rows({"myopic": myopic, "prep-myopic": prepped}, prep))
    header, _, mine, other = report.table_markdown(summary).splitlines()[:4]
    col = _cells(header).index("Improvement net of prep")
    assert _cells(mine)[0] == report.LABELS["myopic"] and _cells(mine)[col] == ""
    e = {x["planner"]: x for x in summary["table"]}["prep-myopic"]
    assert e["net_improvement_pct"] == pytest.approx(100 * (1 - 500 / 600))
    lo, hi = e["net_improvement_lo"], e["net_improvement_hi"]
    assert _cells(other)[col] == f"16.7 % [{lo:.1f}, {hi:.1f}]"


def test_without_both_policies_there_is_no_example_sequence():
    rows = _rows({"myopic": _seqs(1, 10)})
    assert report.pick_example(rows, "ap") is None
    assert report.pick_example(_rows({"ap": _seqs(1, 10)}), "ap") is None
    assert report.choose_example(rows) is None


def test_a_damaged_quality_file_is_a_warning_and_the_report_is_written(
    tmp_path, monkeypatch, caplog
):
    from antplan.experiments import evaluate

    rows = _rows({"myopic": _seqs(2, 10), "ap": _seqs(2, 8)})
    model = tmp_path / "m.pt"
    quality = tmp_path / "m.quality.json"
    quality.write_text("{not json")
    with pytest.raises(AntplanError) as damaged:
        read_json(quality)
    monkeypatch.setattr(evaluate, "load_rows", lambda folder: rows)
    cfg = SimpleNamespace(domain="blockworld", model=str(model))
    monkeypatch.setattr(evaluate, "load_config", lambda folder: cfg)
    monkeypatch.setattr(report, "cost_by_index_png", lambda rows, path: None)  # tested above
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.report"):
        summary = report.write_report(tmp_path / "r", tmp_path / "out", example=False)
    records = caplog.records
    assert [r.getMessage() for r in records] == [f"no estimator quality ({damaged.value})"]
    assert summary["estimator"] is None
    md = (tmp_path / "out" / "table.md").read_text()
    assert md == "# Table I: average cost per task\n\n" + report.table_markdown(summary)
    assert md.splitlines()[2] == report.TABLE_HEADER
