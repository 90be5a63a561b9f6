"""The results blocks of README.md and docs/results.md, rendered from one run record.

A *record* (``docs/results/summary-paper.json``) gathers what a ``reproduce`` run wrote:
``report/summary.json``, ``timings.json``, ``scale.json`` and ``model.quality.json``. Each block
sits between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` and is rendered from the record
alone, so a test can re-render it and compare (``scripts/readme_results.py`` writes them).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import read_json
from antplan.experiments.report import LABELS, N_BOOT, oracle_sentence, table_markdown

RECORD_VERSION = 1
SHORT = {**LABELS, "oracle-ap": "Oracle A.P.", "oracle-prep": "Oracle Prep + A.P."}
"""Approach names in the README table (the oracles' environments are added)."""


def make_record(run: str | Path) -> dict[str, Any]:
    """The record of a ``reproduce`` folder ``run`` (its summary, timings, scale, model quality)."""
    run = Path(run)
    record: dict[str, Any] = {"record_version": RECORD_VERSION}
    for key, name in (
        ("scale", "scale.json"),
        ("timings", "timings.json"),
        ("summary", "report/summary.json"),
        ("model_quality", "model.quality.json"),
    ):
        record[key] = read_json(run / name)
    return record


def _pct(x: float | None, digits: int = 1) -> str:
    return "" if x is None else f"{x:.{digits}f}"


def _ival(lo: float | None, hi: float | None, scale: float = 1.0, digits: int = 1) -> str:
    if lo is None or hi is None:
        return ""
    return f"[{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"


def _cell(e: dict, key: str) -> str:
    """``x.y % [lo, hi]`` for the improvement ``key`` of a table entry, or empty."""
    if e.get(f"{key}_pct") is None:
        return ""
    ival = _ival(e.get(f"{key}_lo"), e.get(f"{key}_hi"))
    return f"{e[f'{key}_pct']:.1f} %" + (f" {ival}" if ival else "")


def _row(e: dict, n_envs: int) -> str:
    name = SHORT.get(e["planner"], e["label"])
    if e["environments"] != n_envs:
        name += f" ({e['environments']} envs)"
    avg = f"{e['avg_cost']:.1f}"
    if e.get("avg_cost_lo") is not None:
        avg += f" {_ival(e['avg_cost_lo'], e['avg_cost_hi'])}"
    net = _cell(e, "net_improvement") if e["prep_cost_per_sequence"] else ""
    paper = "" if e["paper_avg_cost"] is None else f"{e['paper_avg_cost']:.1f}"
    if e["paper_improvement_pct"] is not None:
        paper += f" ({e['paper_improvement_pct']:.1f} %)"
    prep = f"{e['prep_cost_per_sequence']:.0f}" if e["prep_cost_per_sequence"] else ""
    return (
        f"| {name} | {avg} | {_cell(e, 'improvement')} | {prep} | {net} | "
        f"{_cell(e, 'late_improvement')} | {paper} |"
    )


def _minutes(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m} min {s} s" if m else f"{s} s"


def _run_sentence(record: dict[str, Any]) -> str:
    t, sc = record["timings"], record["scale"]
    stages = ", ".join(f"{k} {v:.0f} s" for k, v in t.items())
    n_eval = sc["eval_envs"][1] - sc["eval_envs"][0]
    return (
        f"`antplan reproduce --scale {sc['name']}`: {_minutes(sum(t.values()))} in all "
        f"({stages}). Average cost per task over {n_eval} evaluation environments x "
        f"{sc['sequences']} sequences x {sc['length']} tasks, with environment-level 95 % "
        f"intervals (a two-stage bootstrap: environments, then sequences within each; "
        f"{N_BOOT:,} resamples); improvements are over myopic on the same sequences."
    )


def _prep_sentence(by: dict[str, dict], length: int) -> str:
    e, m = by.get("prep-myopic"), by.get("myopic")
    if not e or not m or e.get("net_improvement_pct") is None:
        return ""
    worth = e["prep_cost_per_sequence"] / m["avg_cost"]
    first_late = -(-length // 2) + 1  # tasks with 0-based index >= length / 2, 1-based
    return (
        f"Preparation costs {e['prep_cost_per_sequence']:.0f} per sequence (the cost of "
        f'{worth:.1f} myopic tasks). As in the paper, "vs myopic" does not charge it; charged '
        f'to the sequence ("net of prep"), prep + myopic improves on myopic by '
        f"{_cell(e, 'net_improvement')} over the {length} tasks; over tasks "
        f'{first_late}-{length} alone ("last half", preparation not charged) by '
        f"{_cell(e, 'late_improvement')}."
    )


def _model_sentence(quality: dict[str, Any]) -> str:
    val = (quality or {}).get("val") or {}
    model, const = val.get("model") or {}, val.get("mean_predictor") or {}
    if model.get("mae") is None:
        return ""
    out = f"The estimator: validation MAE {model['mae']:.1f}"
    if const.get("mae") is not None:
        out += f" against {const['mae']:.1f} for a constant"
    if model.get("spearman_within_env") is not None:
        out += f", within-environment Spearman {model['spearman_within_env']:.2f}"
    return out + "."


def render_readme(record: dict[str, Any]) -> str:
    """The README's results block: the run, the short Table I, what preparation buys."""
    summary = record["summary"]
    by = {e["planner"]: e for e in summary["table"]}
    n_envs = max(e["environments"] for e in summary["table"])
    lines = [
        _run_sentence(record),
        "",
        "| approach | avg cost / task | vs myopic | prep cost / seq | net of prep | last half "
        "| paper |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *(_row(e, n_envs) for e in summary["table"]),
        "",
    ]
    frac = summary.get("oracle_fraction")
    extra = [
        _prep_sentence(by, record["scale"]["length"]),
        oracle_sentence(frac) if frac else "",
        _model_sentence(record.get("model_quality")),
    ]
    lines.append(" ".join(s for s in extra if s))
    return "\n".join(lines) + "\n"


def render_docs(record: dict[str, Any]) -> str:
    """docs/results.md's block: the run and the full Table I of ``antplan report``."""
    return _run_sentence(record) + "\n\n" + table_markdown(record["summary"])


BLOCKS: dict[str, tuple[str, Callable[[dict[str, Any]], str]]] = {
    "results": ("README.md", render_readme),
    "results-table": ("docs/results.md", render_docs),
}
"""Block name -> (file, relative to the repository, that holds it; its renderer)."""


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->\n", f"<!-- {name}:end -->"


def _span(text: str, name: str, where: str) -> tuple[int, int]:
    begin, end = _markers(name)
    if text.count(begin) != 1 or text.count(end) != 1:
        raise AntplanError(f"{where}: needs exactly one '{begin.strip()}' and one '{end}' line")
    a, b = text.index(begin) + len(begin), text.index(end)
    if b < a:
        raise AntplanError(f"{where}: '{end}' comes before '{begin.strip()}'")
    return a, b


def block(text: str, name: str, where: str = "text") -> str:
    """The text between the markers of block ``name``."""
    a, b = _span(text, name, where)
    return text[a:b]


def replace_block(text: str, name: str, body: str, where: str = "text") -> str:
    """``text`` with block ``name`` replaced by ``body``."""
    a, b = _span(text, name, where)
    return text[:a] + body + text[b:]


def stale_blocks(record: dict[str, Any], root: str | Path) -> list[str]:
    """The blocks under ``root`` that differ from what ``record`` renders (as 'file: name')."""
    out = []
    for name, (rel, render) in BLOCKS.items():
        path = Path(root) / rel
        if block(path.read_text(encoding="utf-8"), name, str(path)) != render(record):
            out.append(f"{rel}: {name}")
    return out
