"""The results blocks of README.md and the docs, each rendered from one run record.

A *record* (:data:`RECORDS`: ``docs/results/summary-paper.json`` for the blockworld,
``docs/results/summary-restaurant-paper.json`` for the restaurant) gathers what a ``reproduce``
run wrote: ``report/summary.json``, ``timings.json``, ``scale.json`` and ``model.quality.json``.
Each block (:data:`BLOCKS`) names its record, sits between ``<!-- NAME:begin -->`` and
``<!-- NAME:end -->`` and is rendered from that record alone, so a test can re-render it and
compare (``scripts/readme_results.py`` writes them).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import read_json
from antplan.domains import DEFAULT_DOMAIN
from antplan.experiments.report import LABELS, N_BOOT, oracle_sentence, table_markdown

RECORD_VERSION = 1
RECORDS = {
    "paper": "docs/results/summary-paper.json",
    "restaurant-paper": "docs/results/summary-restaurant-paper.json",
}
"""Record key -> the record's file, relative to the repository."""
SHORT = {**LABELS, "oracle-ap": "Oracle A.P.", "oracle-prep": "Oracle Prep + A.P."}
"""Approach names in the README table (the oracles' environments are added)."""


def make_record(run: str | Path) -> dict[str, Any]:
    """The record of a ``reproduce`` folder ``run``: its summary, timings, scale, model quality
    and the SHA-256 digests of what the run made (:func:`artifacts`)."""
    run = Path(run)
    record: dict[str, Any] = {"record_version": RECORD_VERSION}
    for key, name in (
        ("scale", "scale.json"),
        ("timings", "timings.json"),
        ("summary", "report/summary.json"),
        ("model_quality", "model.quality.json"),
    ):
        record[key] = read_json(run / name)
    record["estimator"] = estimator_of(run)
    record["artifacts"] = artifacts(run)
    return record


ESTIMATOR_FIELDS = {"arch": "sage", "pool": "mean", "widths": None, "hidden": 32,
                    "edge_features": False}  # fmt: skip
"""The architecture fields of a run's ``model.config.json`` a record keeps (with the values of
a training record that predates them)."""


def estimator_of(run: str | Path) -> dict[str, Any] | None:
    """The architecture of a ``reproduce`` folder's model (None without its training record)."""
    path = Path(run) / "model.config.json"
    if not path.exists():
        return None
    cfg = read_json(path)
    return {k: cfg.get(k, default) for k, default in ESTIMATOR_FIELDS.items()}


def estimator_words(est: Mapping[str, Any]) -> str:
    """``{"arch": "sage", "hidden": 32, ...}`` -> "3 SAGEConv layers of width 32, mean pooling"."""
    name = {"sage": "SAGEConv", "transformer": "TransformerConv"}.get(est["arch"], est["arch"])
    widths = est.get("widths")
    shape = "-".join(str(w) for w in widths) if widths else f"3 layers of width {est['hidden']}"
    out = f"{name} ({shape}), {est['pool']} pooling"
    return out + (", edge features" if est.get("edge_features") else "")


def artifacts(run: str | Path) -> dict[str, str]:
    """SHA-256 digests of a ``reproduce`` folder's products: each data set (over its shards'
    certified checksums, in order), the model file and the results' rows without their
    timing columns (:func:`untimed_rows_digest`), so that two runs can be compared byte for
    byte (:func:`compare_records`); what a folder lacks is left out. Table I itself is
    compared figure by figure (its CSV holds the time per task)."""
    import hashlib

    from antplan.anticipation.labels import dataset_checksums
    from antplan.core.io import file_sha256
    from antplan.experiments.evaluate import result_shards

    run = Path(run)

    def over(pairs) -> str:
        h = hashlib.sha256()
        for path, sha in pairs:
            h.update(f"{Path(path).name} {sha}\n".encode())
        return h.hexdigest()

    out = {}
    for name in ("data/train", "data/test"):
        if (run / name).is_dir():
            out[name] = over(dataset_checksums(run / name))
    if (run / "model.pt").is_file():
        out["model.pt"] = file_sha256(run / "model.pt")
    if (run / "results").is_dir():
        out["results"] = untimed_rows_digest(result_shards(run / "results"))
    return out


TIMING_COLUMNS = ("seconds", "prep_seconds")
"""Result columns that measure time: left out of the results' digest."""


def untimed_rows_digest(shards) -> str:
    """SHA-256 over every result shard's columns but :data:`TIMING_COLUMNS`, shard by shard
    in order (name, column names, then each column's values as bytes)."""
    import hashlib

    import numpy as np
    import pyarrow.parquet as pq

    h = hashlib.sha256()
    for path in shards:
        table = pq.read_table(path)
        h.update(f"{Path(path).name}\n".encode())
        for name in table.column_names:
            if name in TIMING_COLUMNS:
                continue
            col = table.column(name)
            h.update(f"{name}\n".encode())
            if col.type == "string":
                h.update("\0".join(col.to_pylist()).encode())
            else:
                h.update(np.ascontiguousarray(col.to_numpy(zero_copy_only=False)).tobytes())
    return h.hexdigest()


_UNTIMED = ("seconds", "timings")
"""Record fields that measure time, not results: never compared."""


def compare_records(committed: Mapping[str, Any], fresh: Mapping[str, Any]) -> list[str]:
    """Every figure of ``fresh`` that differs from ``committed`` (both records), one line each
    (``path: committed -> fresh``); timings are left out, and a record without ``artifacts``
    (made before they were recorded) is compared without them."""
    out: list[str] = []
    for key in ("scale", "summary", "model_quality", "artifacts"):
        if key == "artifacts" and key not in committed:
            continue
        _diff(committed.get(key), fresh.get(key), key, out)
    return out


def _diff(a: Any, b: Any, path: str, out: list[str]) -> None:
    if any(word in path.rsplit(".", 1)[-1] for word in _UNTIMED):
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for k in dict.fromkeys([*a, *b]):
            _diff(a.get(k), b.get(k), f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            name = x.get("planner", i) if isinstance(x, dict) else i
            _diff(x, y, f"{path}[{name}]", out)
    elif a != b:
        out.append(f"{path}: {_short(a)} -> {_short(b)}")


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def record_key(record: Mapping[str, Any]) -> str:
    """The :data:`RECORDS` key of ``record``'s run: ``paper`` for the default domain (whose
    scale.json names none), ``DOMAIN-paper`` otherwise."""
    domain = (record.get("scale") or {}).get("domain") or DEFAULT_DOMAIN
    return "paper" if domain == DEFAULT_DOMAIN else f"{domain}-paper"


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
        imp = f"{e['paper_improvement_pct']:.1f} %"
        paper = f"{paper} ({imp})" if paper else imp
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
    domain = sc.get("domain")
    command = "antplan reproduce" + (f" --domain {domain}" if domain else "")
    out = (
        f"`{command} --scale {sc['name']}`: {_minutes(sum(t.values()))} in all "
        f"({stages}). Average cost per task over {n_eval} evaluation environments x "
        f"{sc['sequences']} sequences x {sc['length']} tasks, with environment-level 95 % "
        f"intervals (a two-stage bootstrap: environments, then sequences within each; "
        f"{N_BOOT:,} resamples); improvements are over myopic on the same sequences."
    )
    est = record.get("estimator")
    if est:
        out += (
            f" A.P. chooses among the candidates of `{sc.get('candidates', 'alg1')}` by plan "
            f"cost + {sc.get('ap_weight', 1.0):g} x V (`ap_weight`; the oracles too); the "
            f"estimator: {estimator_words(est)}."
        )
    return out


def _prep_sentence(by: dict[str, dict], length: int, paper: bool = True) -> str:
    """What preparation costs and buys; ``paper``: the figures beside ours are the paper's
    (the blockworld), whose convention "vs myopic" follows."""
    e, m = by.get("prep-myopic"), by.get("myopic")
    if not e or not m or e.get("net_improvement_pct") is None:
        return ""
    worth = e["prep_cost_per_sequence"] / m["avg_cost"]
    first_late = -(-length // 2) + 1  # tasks with 0-based index >= length / 2, 1-based
    like = "As in the paper" if paper else "As for the blockworld"
    return (
        f"Preparation costs {e['prep_cost_per_sequence']:.0f} per sequence (the cost of "
        f'{worth:.1f} myopic tasks). {like}, "vs myopic" does not charge it; charged '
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


def _published_sentence(summary: dict[str, Any]) -> str:
    """What the last column shows, for a summary that names its published source (none for
    the blockworld, whose column is the paper's Table I as the prose around it says)."""
    label = summary.get("published_label")
    if not label:
        return ""
    name = label.lower()
    avg = any(e["paper_avg_cost"] is not None for e in summary["table"])
    what = (
        "average cost per task and, in brackets, its cost reduction against myopic"
        if avg
        else "cost reduction against myopic"
    )
    out = f'Column "{name}": its reported {what} (shown positive, as "vs myopic" shows ours).'
    if summary.get("published_source"):
        out += f" {label} figures: {summary['published_source']}."
    return out


def render_readme(record: dict[str, Any]) -> str:
    """The README's results block: the run, the short Table I, what preparation buys."""
    summary = record["summary"]
    by = {e["planner"]: e for e in summary["table"]}
    n_envs = max(e["environments"] for e in summary["table"])
    label = summary.get("published_label")
    lines = [
        _run_sentence(record),
        "",
        "| approach | avg cost / task | vs myopic | prep cost / seq | net of prep | last half "
        f"| {(label or 'paper').lower()} |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *(_row(e, n_envs) for e in summary["table"]),
        "",
    ]
    frac = summary.get("oracle_fraction")
    extra = [
        _published_sentence(summary),
        _prep_sentence(by, record["scale"]["length"], paper=not label),
        oracle_sentence(frac) if frac else "",
        _model_sentence(record.get("model_quality")),
    ]
    lines.append(" ".join(s for s in extra if s))
    return "\n".join(lines) + "\n"


def render_docs(record: dict[str, Any]) -> str:
    """A docs page's block: the run and the full Table I of ``antplan report``."""
    return _run_sentence(record) + "\n\n" + table_markdown(record["summary"])


BLOCKS: dict[str, tuple[str, str, Callable[[dict[str, Any]], str]]] = {
    "results": ("paper", "README.md", render_readme),
    "results-table": ("paper", "docs/results.md", render_docs),
    "restaurant-results": ("restaurant-paper", "README.md", render_readme),
    "restaurant-results-table": ("restaurant-paper", "docs/results-restaurant.md", render_docs),
}
"""Block name -> (its record's :data:`RECORDS` key; the file, relative to the repository, that
holds it; its renderer)."""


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


def read_text(path: Path) -> str:
    """The text of the file ``path`` that holds blocks (missing: an :class:`AntplanError`)."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such file") from None
    except OSError as exc:
        raise AntplanError(f"{path}: cannot read ({exc.strerror or exc})") from None


def rendered(records: Mapping[str, dict[str, Any]]) -> list[tuple[str, str, str]]:
    """(block name, file, body) of every block whose record is in ``records`` ({key: record},
    or one record, which is then the record of its own key, :func:`record_key`)."""
    if "record_version" in records:
        records = {record_key(records): records}
    return [
        (name, rel, render(records[key]))
        for name, (key, rel, render) in BLOCKS.items()
        if key in records
    ]


def stale_blocks(records: Mapping[str, dict[str, Any]], root: str | Path) -> list[str]:
    """The blocks under ``root`` that differ from what their record renders (as 'file: name');
    ``records`` as in :func:`rendered` (blocks whose record is not in it are not checked)."""
    out = []
    for name, rel, body in rendered(records):
        path = Path(root) / rel
        if block(read_text(path), name, str(path)) != body:
            out.append(f"{rel}: {name}")
    return out
