"""The evaluation report: the paper's Table I, the cost-per-task-index figure, an example.

Statistics. The unit of pairing is a sequence (environment, sequence index): every planner
solved the same tasks from the same start. A planner's average cost per task is the mean over all
its executed tasks; its 95 % interval is the normal interval over per-sequence means. The
improvement over myopic is 100 (1 - sum of the planner's costs / sum of myopic's costs) over the
sequences both ran, with a paired percentile bootstrap over sequences (resampling sequences with
replacement, fixed seed). The fraction of oracle-ap's improvement that ap achieves is
(myopic - ap) / (myopic - oracle-ap) in summed cost over the sequences all three ran, with the
same bootstrap.
"""

from __future__ import annotations

import csv
import io
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from antplan.anticipation.planners import POLICY_NAMES
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path, write_json_atomic, write_text_atomic

log = logging.getLogger(__name__)

PAPER = {"myopic": 827.8, "ap": 785.1, "prep-myopic": 779.0, "prep-ap": 735.9}
"""The paper's Table I: average cost per task (32 environments x 100 sequences x 10 tasks)."""
LABELS = {
    "myopic": "N.L. Myopic",
    "ap": "A.P.",
    "prep-myopic": "Prep + N.L. Myopic",
    "prep-ap": "Prep + A.P.",
    "oracle-ap": "Oracle A.P. (exact V_AP)",
    "oracle-prep": "Oracle Prep + A.P. (exact V_AP)",
}
ORDER = POLICY_NAMES
"""The order of policies in tables and figures."""
N_BOOT = 10_000
BOOT_SEED = 0


# -- statistics -------------------------------------------------------------------------------
def improvement(base: np.ndarray, other: np.ndarray) -> float:
    """100 (1 - sum(other) / sum(base)): the percentage by which ``other`` is cheaper."""
    return float(100.0 * (1.0 - np.sum(other) / np.sum(base)))


def bootstrap_indices(n: int, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> np.ndarray:
    """The resampling matrix (n_boot, n) of sequence indices, drawn with replacement."""
    return np.random.default_rng(seed).integers(0, n, size=(n_boot, n))


def paired_bootstrap(
    base: Sequence[float],
    other: Sequence[float],
    n_boot: int = N_BOOT,
    seed: int = BOOT_SEED,
    idx: np.ndarray | None = None,
) -> tuple[float, float, float]:
    """Improvement of ``other`` over ``base`` (paired per-sequence costs) and its 95 % interval.

    Returns (point estimate, 2.5th percentile, 97.5th percentile) of the bootstrap distribution
    of :func:`improvement` over resampled sequences.
    """
    base, other = np.asarray(base, dtype=np.float64), np.asarray(other, dtype=np.float64)
    if base.shape != other.shape or base.ndim != 1 or len(base) == 0:
        raise AntplanError("paired bootstrap: needs two equally long, non-empty cost vectors")
    idx = bootstrap_indices(len(base), n_boot, seed) if idx is None else idx
    boot = 100.0 * (1.0 - other[idx].sum(axis=1) / base[idx].sum(axis=1))
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return improvement(base, other), float(lo), float(hi)


def fraction_bootstrap(
    base, ap, oracle, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> tuple[float, float, float]:
    """(myopic - ap) / (myopic - oracle) in summed cost, with a paired 95 % bootstrap interval."""
    base, ap, oracle = (np.asarray(x, dtype=np.float64) for x in (base, ap, oracle))
    idx = bootstrap_indices(len(base), n_boot, seed)
    b, a, o = base[idx].sum(axis=1), ap[idx].sum(axis=1), oracle[idx].sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = (b - a) / (b - o)
    boot = boot[np.isfinite(boot)]
    gap = base.sum() - oracle.sum()
    point = float((base.sum() - ap.sum()) / gap) if gap != 0 else float("nan")
    if not len(boot):
        return point, float("nan"), float("nan")
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return point, float(lo), float(hi)


def mean_ci(per_sequence_means: np.ndarray) -> float:
    """Half-width of the normal 95 % interval of the mean of per-sequence means."""
    x = np.asarray(per_sequence_means, dtype=np.float64)
    return float(1.96 * x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")


# -- tables from rows -------------------------------------------------------------------------
def sequence_costs(rows: dict[str, np.ndarray]) -> dict[str, dict[tuple[int, int], np.ndarray]]:
    """planner -> {(env, sequence): cost of each task in index order}."""
    out: dict[str, dict[tuple[int, int], np.ndarray]] = {}
    order = np.lexsort((rows["index"], rows["sequence"], rows["env"]))
    for i in order:
        key = (int(rows["env"][i]), int(rows["sequence"][i]))
        out.setdefault(rows["planner"][i], {}).setdefault(key, []).append(int(rows["cost"][i]))
    return {p: {k: np.array(v) for k, v in d.items()} for p, d in out.items()}


def paired(costs, a: str, b: str) -> tuple[np.ndarray, np.ndarray, list]:
    """Per-sequence total costs of ``a`` and ``b`` over the sequences both ran."""
    keys = sorted(set(costs[a]) & set(costs[b]))
    return (
        np.array([costs[a][k].sum() for k in keys], dtype=np.float64),
        np.array([costs[b][k].sum() for k in keys], dtype=np.float64),
        keys,
    )


def policy_entry(rows: dict[str, np.ndarray], costs, p: str) -> dict[str, Any]:
    """Table I's row of policy ``p``: costs, interval, improvement over myopic, the paper's."""
    seqs = costs[p]
    means = np.array([v.mean() for v in seqs.values()])
    mask = rows["planner"] == p
    entry = {
        "planner": p,
        "label": LABELS.get(p, p),
        "environments": len({k[0] for k in seqs}),
        "sequences": len(seqs),
        "tasks": int(mask.sum()),
        "avg_cost": float(rows["cost"][mask].mean()),
        "ci95": mean_ci(means),
        "improvement_pct": None,
        "improvement_lo": None,
        "improvement_hi": None,
        "paper_avg_cost": PAPER.get(p),
        "paper_improvement_pct": (
            round(100 * (1 - PAPER[p] / PAPER["myopic"]), 1)
            if p in PAPER and p != "myopic"
            else None
        ),
        "seconds_per_task": float(rows["seconds"][mask].mean()),
        "candidates_per_task": float(rows["candidates"][mask].mean()),
        "deviated_fraction": float(rows["deviated"][mask].mean()) if "deviated" in rows else None,
        "prep_cost_per_sequence": float(rows["prep_cost"][mask].sum() / len(seqs)),
        "prep_seconds_per_sequence": float(rows["prep_seconds"][mask].sum() / len(seqs)),
        "total_seconds": float(rows["seconds"][mask].sum() + rows["prep_seconds"][mask].sum()),
    }
    if p != "myopic" and "myopic" in costs:
        base, other, keys = paired(costs, "myopic", p)
        if keys:
            point, lo, hi = paired_bootstrap(base, other)
            entry.update(
                improvement_pct=point,
                improvement_lo=lo,
                improvement_hi=hi,
                myopic_same_sequences=float(
                    base.sum() / sum(len(costs["myopic"][k]) for k in keys)
                ),
            )
    return entry


def oracle_fraction(costs) -> dict[str, Any] | None:
    """The fraction of oracle-ap's improvement that ap achieves, where all three ran."""
    if not all(p in costs for p in ("myopic", "ap", "oracle-ap")):
        return None
    keys = sorted(set(costs["myopic"]) & set(costs["ap"]) & set(costs["oracle-ap"]))
    if not keys:
        return None
    tot = {
        p: np.array([costs[p][k].sum() for k in keys], dtype=np.float64)
        for p in ("myopic", "ap", "oracle-ap")
    }
    point, lo, hi = fraction_bootstrap(tot["myopic"], tot["ap"], tot["oracle-ap"])
    n_tasks = sum(len(costs["myopic"][k]) for k in keys)
    return {
        "environments": len({k[0] for k in keys}),
        "sequences": len(keys),
        "myopic": float(tot["myopic"].sum() / n_tasks),
        "ap": float(tot["ap"].sum() / n_tasks),
        "oracle_ap": float(tot["oracle-ap"].sum() / n_tasks),
        "fraction": point,
        "lo": lo,
        "hi": hi,
    }


def summarise(rows: dict[str, np.ndarray]) -> dict[str, Any]:
    """Table I (one dict per policy) and the oracle fraction, from the result rows."""
    costs = sequence_costs(rows)
    policies = [p for p in ORDER if p in costs] + sorted(set(costs) - set(ORDER))
    table = [policy_entry(rows, costs, p) for p in policies]
    return {"table": table, "oracle_fraction": oracle_fraction(costs)}


def _fmt(x, digits: int = 1) -> str:
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{digits}f}"


def table_markdown(summary: dict[str, Any]) -> str:
    lines = [
        "| Approach | Envs | Sequences | Avg cost / task | 95% CI | Improvement vs myopic | "
        "95% CI (paired bootstrap) | Myopic on the same sequences | Paper avg cost | "
        "Paper improvement | Prep cost / seq | "
        "Candidates / task | Not myopic's choice | Time / task |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for e in summary["table"]:
        imp = "" if e["improvement_pct"] is None else f"{e['improvement_pct']:.1f} %"
        ci = (
            ""
            if e["improvement_lo"] is None
            else f"[{e['improvement_lo']:.1f}, {e['improvement_hi']:.1f}] %"
        )
        paper_imp = "" if e["paper_improvement_pct"] is None else f"{e['paper_improvement_pct']} %"
        lines.append(
            f"| {e['label']} | {e['environments']} | {e['sequences']} | {_fmt(e['avg_cost'])} | "
            f"± {_fmt(e['ci95'])} | {imp} | {ci} | {_fmt(e.get('myopic_same_sequences'))} | "
            f"{_fmt(e['paper_avg_cost'])} | {paper_imp} | "
            f"{_fmt(e['prep_cost_per_sequence'])} | {_fmt(e['candidates_per_task'])} | "
            f"{_fmt(100 * (e['deviated_fraction'] or 0))} % | "
            f"{e['seconds_per_task'] * 1e3:.1f} ms |"
        )
    frac = summary.get("oracle_fraction")
    if frac:
        lines += [
            "",
            f"Fraction of oracle-ap's improvement that ap achieves (on the {frac['environments']} "
            f"environments, {frac['sequences']} sequences where the oracle ran): "
            f"{100 * frac['fraction']:.0f} % (95 % CI [{100 * frac['lo']:.0f}, "
            f"{100 * frac['hi']:.0f}] %); avg cost per task there: myopic {frac['myopic']:.1f}, "
            f"ap {frac['ap']:.1f}, oracle-ap {frac['oracle_ap']:.1f}.",
        ]
    return "\n".join(lines) + "\n"


def table_csv(summary: dict[str, Any]) -> str:
    keys = [
        "planner",
        "label",
        "environments",
        "sequences",
        "tasks",
        "avg_cost",
        "ci95",
        "improvement_pct",
        "improvement_lo",
        "improvement_hi",
        "paper_avg_cost",
        "paper_improvement_pct",
        "prep_cost_per_sequence",
        "prep_seconds_per_sequence",
        "seconds_per_task",
        "total_seconds",
        "candidates_per_task",
        "deviated_fraction",
    ]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for e in summary["table"]:
        w.writerow(
            [
                "" if e.get(k) is None else (round(e[k], 4) if isinstance(e[k], float) else e[k])
                for k in keys
            ]
        )
    return buf.getvalue()


# -- figures ----------------------------------------------------------------------------------
def _draw_lines(ax, costs, planners, title: str) -> None:
    for p in planners:
        m = np.array(list(costs[p].values()), dtype=np.float64)  # (sequences, length)
        x = np.arange(1, m.shape[1] + 1)
        mean = m.mean(axis=0)
        half = 1.96 * m.std(axis=0, ddof=1) / np.sqrt(len(m)) if len(m) > 1 else 0 * mean
        style = "--" if p.startswith("oracle") else "-"
        (line,) = ax.plot(x, mean, style, marker="o", ms=3, label=LABELS.get(p, p))
        ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_xticks(x)
    ax.set_xlabel("task index in the sequence")
    ax.set_ylabel("average cost of the task")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)


def cost_by_index_png(rows: dict[str, np.ndarray], path: str | Path) -> None:
    """Mean cost at each task index per planner with 95 % bands (the paper's Fig. 5).

    If the oracles ran on a subset of the environments, a second panel shows every planner on
    that subset only, so that the oracle lines are compared on the same sequences.
    """
    from matplotlib.figure import Figure

    costs = sequence_costs(rows)
    planners = [p for p in ORDER if p in costs] + sorted(set(costs) - set(ORDER))
    all_keys = set().union(*(set(v) for v in costs.values()))
    full = [p for p in planners if set(costs[p]) == all_keys]
    partial = [p for p in planners if p not in full]
    n_env = len({k[0] for k in all_keys})
    panels = 2 if partial else 1
    fig = Figure(figsize=(6.4 * panels, 4.2))
    ax = fig.add_subplot(1, panels, 1)
    _draw_lines(ax, costs, full, f"{n_env} environments, {len(all_keys)} sequences (95 % bands)")
    if partial:
        keys = set.intersection(*(set(costs[p]) for p in partial))
        sub = {p: {k: v for k, v in costs[p].items() if k in keys} for p in planners}
        ax2 = fig.add_subplot(1, 2, 2, sharey=ax)
        n_sub = len({k[0] for k in keys})
        _draw_lines(
            ax2,
            sub,
            planners,
            f"the {n_sub} environments the oracles ran on, {len(keys)} sequences",
        )
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=150, bbox_inches="tight")


def pick_example(rows: dict[str, np.ndarray], other: str = "ap") -> tuple[int, int] | None:
    """The sequence where ``other`` pays more than myopic on task 1 and gains most over tasks
    1-2 (the side effect avoided); failing that, the largest gain over tasks 1-2."""
    costs = sequence_costs(rows)
    if "myopic" not in costs or other not in costs:
        return None
    best, best_key = None, None
    for key in sorted(set(costs["myopic"]) & set(costs[other])):
        m, a = costs["myopic"][key], costs[other][key]
        if len(m) < 2:
            continue
        score = (bool(a[0] > m[0]), float(m[:2].sum() - a[:2].sum()))
        if best is None or score > best:
            best, best_key = score, key
    return best_key


def example_png(results: str | Path, rows: dict[str, np.ndarray], path: str | Path) -> str | None:
    """Replay the chosen sequence for myopic and ap (else oracle-ap) and draw its first two
    tasks side by side: one row per planner, the plan of each task drawn on its start state."""
    from antplan.core.domain import Panel
    from antplan.domains import domain_of
    from antplan.experiments.evaluate import load_config, replay

    present = set(rows["planner"])
    other = "ap" if "ap" in present else "oracle-ap"
    key = pick_example(rows, other)
    if key is None:
        return None
    cfg = load_config(results)
    env, runs = replay(cfg, key[0], key[1], ("myopic", other))
    panels = []
    for name in ("myopic", other):
        run = runs[name]
        state, total = run.start, 0
        for i in range(2):
            d = run.decisions[i]
            total += d.cost
            panels.append(
                Panel(
                    state,
                    d.actions,
                    f"{LABELS[name]}: task {i + 1} '{run.tasks[i]}', cost {d.cost}",
                )
            )
            state = d.end_state
        panels.append(Panel(state, (), f"{LABELS[name]}: after 2 tasks, total {total}"))
    domain_of(env).render_sequence(
        path,
        env,
        panels,
        columns=3,
        title=f"environment {key[0]}, sequence {key[1]}: {LABELS['myopic']} (top) "
        f"vs {LABELS[other]} (bottom)",
    )
    return f"{other} vs myopic, environment {key[0]}, sequence {key[1]}"


# -- the whole report -------------------------------------------------------------------------
def write_report(results: str | Path, out: str | Path, example: bool = True) -> dict[str, Any]:
    """Write table.md, table.csv, summary.json, cost_by_index.png and example.png into ``out``."""
    from antplan.experiments.evaluate import load_rows

    out = Path(out)
    rows = load_rows(results)
    summary = summarise(rows)
    write_text_atomic(
        out / "table.md", "# Table I: average cost per task\n\n" + table_markdown(summary)
    )
    write_text_atomic(out / "table.csv", table_csv(summary))
    cost_by_index_png(rows, out / "cost_by_index.png")
    summary["example"] = None
    if example:
        try:
            summary["example"] = example_png(results, rows, out / "example.png")
        except AntplanError as exc:  # e.g. the model file has moved: the rest still stands
            log.warning("no example figure (%s)", exc)
    write_json_atomic(out / "summary.json", summary)
    return summary
