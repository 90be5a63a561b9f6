"""The evaluation report: the paper's Table I, the cost-per-task-index figure, an example.

Statistics. The unit is a sequence (environment, sequence index): every planner solved the same
tasks from the same start. Sequences of one environment are correlated (they share its layout,
costs and task distribution), so every interval is environment-level: a two-stage percentile
bootstrap that draws environments with replacement, then sequences with replacement inside each
drawn environment (:func:`bootstrap_sums`), paired (the same resampled units for every policy of
a comparison), with a fixed seed. Average cost per task is summed cost / tasks; the improvement
over myopic is 100 (1 - sum of the planner's costs / sum of myopic's) over the sequences both
ran; net of preparation, the preparation cost is added to the planner's costs; the last-half
improvement counts tasks with index >= length / 2 only. The fraction of oracle-ap's improvement
that ap achieves is (myopic - ap) / (myopic - oracle-ap) in summed cost over the sequences all
three ran. The sequence-level bootstrap (sequences as if independent) is kept as a labelled extra
interval of the improvement and the fraction only.

Published figures. Beside ours, each policy's row shows the figures the domain's source reports
(the optional ``Domain.published``, docs/domains.md): ``paper_avg_cost`` and
``paper_improvement_pct``, where "paper" means the domain's published source (the blockworld:
the paper's Table I; the restaurant: the follow-up's reductions), headed with its label in
table.md. The summary names the source (``published_label``, ``published_source``) unless the
domain is the default one, whose reports stay as they were before domains had figures.
"""

from __future__ import annotations

import csv
import io
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from antplan.anticipation.planners import POLICY_NAMES
from antplan.core.errors import AntplanError, plural
from antplan.core.io import atomic_path, write_json_atomic, write_text_atomic
from antplan.domains import DEFAULT_DOMAIN, get_domain

log = logging.getLogger(__name__)

PUBLISHED_LABEL = "Paper"
"""The heading of the published-figure columns when the domain's ``published`` has no label."""
LABELS = {
    "myopic": "N.L. Myopic",
    "ap": "A.P.",
    "prep-myopic": "Prep + N.L. Myopic",
    "prep-ap": "Prep + A.P.",
    "oracle-ap": "Oracle A.P. (exact V_AP)",
    "oracle-prep": "Oracle Prep + A.P. (exact V_AP)",
}
ORDER = POLICY_NAMES
"""The order of policies in tables and figures (a ``NAME@wW`` variant follows its policy)."""


def label(p: str) -> str:
    """A policy's name in tables and figures: ``ap@w1`` -> ``A.P. (cost + 1 V)``."""
    base, sep, tail = p.partition("@")
    name = LABELS.get(base, base)
    return f"{name} (cost + {tail[1:]} V)" if sep and tail.startswith("w") else name


def ordered(policies) -> list[str]:
    """``policies`` in :data:`ORDER`, each ``NAME@wW`` after its policy (by W), others last."""

    def key(p: str) -> tuple:
        base, sep, tail = p.partition("@")
        rank = ORDER.index(base) if base in ORDER else len(ORDER)
        return (rank, bool(sep), tail if rank == len(ORDER) or not sep else _weight(tail), p)

    return sorted(policies, key=key)


def _weight(tail: str) -> float:
    try:
        return float(tail[1:])
    except ValueError:
        return float("inf")


N_BOOT = 10_000
BOOT_SEED = 0
BOOT_CHUNK = 250
"""Resamples per weight matrix (bounds memory: BOOT_CHUNK x sequences floats)."""


# -- statistics -------------------------------------------------------------------------------
def two_stage_draws(
    sizes: np.ndarray, n: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` two-stage resamples of groups of ``sizes[g]`` units each.

    Returns the group drawn in each of the E slots, ``(n, E)``, and the units drawn inside it,
    ``(n, E, max(sizes))``: slot j of resample b draws ``sizes[groups[b, j]]`` units of that
    group with replacement, ``units[b, j, :sizes[groups[b, j]]]`` (the rest is unused).
    """
    sizes = np.asarray(sizes, dtype=np.int64)
    groups = rng.integers(0, len(sizes), size=(n, len(sizes)))
    drawn = sizes[groups][..., None]
    # floor(U * size) is uniform on 0..size-1 (and twice as fast as integers with an array bound)
    units = (rng.random((n, len(sizes), int(sizes.max()))) * drawn).astype(np.int64)
    return groups, np.minimum(units, drawn - 1)


def draw_weights(sizes: np.ndarray, groups: np.ndarray, units: np.ndarray) -> np.ndarray:
    """How often each unit (groups in order, units in order inside each) is drawn in each
    resample of :func:`two_stage_draws`: an ``(n, sum(sizes))`` float matrix."""
    sizes = np.asarray(sizes, dtype=np.int64)
    n, total = len(groups), int(sizes.sum())
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    used = np.arange(units.shape[2]) < sizes[groups][..., None]
    flat = np.arange(n)[:, None, None] * total + offsets[groups][..., None] + units
    return np.bincount(flat[used], minlength=n * total).reshape(n, total).astype(np.float64)


def bootstrap_sums(
    sizes: Sequence[int], columns: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> np.ndarray:
    """Column sums of ``columns`` (one row per unit, groups in order) over ``n_boot``
    two-stage resamples (groups, then units within each drawn group): ``(n_boot, K)``.

    Every column sees the same resampled units, so statistics of several columns are paired.
    ``sizes=[n_units]`` (one group) is the ordinary bootstrap over units.
    """
    sizes = np.asarray(sizes, dtype=np.int64)
    columns = np.asarray(columns, dtype=np.float64)
    if sizes.ndim != 1 or len(sizes) == 0 or sizes.min() < 1 or columns.shape[0] != sizes.sum():
        raise AntplanError("bootstrap: needs non-empty groups covering the rows of the columns")
    rng = np.random.default_rng(seed)
    out = np.empty((n_boot, columns.shape[1]))
    for start in range(0, n_boot, BOOT_CHUNK):
        n = min(BOOT_CHUNK, n_boot - start)
        out[start : start + n] = draw_weights(sizes, *two_stage_draws(sizes, n, rng)) @ columns
    return out


def percentile_interval(boot: np.ndarray) -> tuple[float, float]:
    """The 2.5th and 97.5th percentiles of the finite bootstrap values (NaN if there are none)."""
    boot = np.asarray(boot, dtype=np.float64)
    boot = boot[np.isfinite(boot)]
    if not len(boot):
        return float("nan"), float("nan")
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(lo), float(hi)


QUANTITIES = ("cost", "tasks", "prep", "late_cost")
"""Per-sequence sums resampled: task costs, tasks, preparation cost, costs of the last half."""


class Resampled:
    """Per-sequence sums of several policies over one set of (env, sequence) units, with their
    two-stage (environment-level) and sequence-level bootstrap replicates.

    ``stat(f)`` evaluates ``f(get)``, where ``get(policy, quantity)`` gives the summed quantity,
    on the point sums and on every replicate of both bootstraps.
    """

    def __init__(self, seqs: dict, keys: list[tuple[int, int]], policies: list[str]) -> None:
        self.keys, self.policies = keys, policies
        self.index = {(p, q): j for j, (p, q) in enumerate(_columns(policies))}
        cols = np.array([[_unit_sums(seqs[p][k])[q] for p, q in self.index] for k in keys])
        envs = [k[0] for k in keys]
        sizes = [envs.count(e) for e in sorted(set(envs))]
        self.environments, self.sequences = len(sizes), len(keys)
        self.point = cols.sum(axis=0)
        self.env_boot = bootstrap_sums(sizes, cols)
        self.seq_boot = bootstrap_sums([len(keys)], cols)

    def stat(self, f) -> dict[str, float]:
        """{point, lo, hi} environment-level and {seq_lo, seq_hi} sequence-level."""
        nan = float("nan")

        def on(sums):
            return lambda p, q: sums[..., self.index[(p, q)]]

        with np.errstate(divide="ignore", invalid="ignore"):
            point = float(f(on(self.point)))
            env = f(on(self.env_boot)) if self.environments > 1 else np.array([nan])
            seq = f(on(self.seq_boot)) if self.sequences > 1 else np.array([nan])
        lo, hi = percentile_interval(env)
        seq_lo, seq_hi = percentile_interval(seq)
        return {"point": point, "lo": lo, "hi": hi, "seq_lo": seq_lo, "seq_hi": seq_hi}


def _columns(policies: list[str]) -> list[tuple[str, str]]:
    return [(p, q) for p in policies for q in QUANTITIES]


def _unit_sums(seq: tuple[np.ndarray, float]) -> dict[str, float]:
    """One sequence's sums: its costs, task count, preparation cost, cost of tasks with index
    >= length / 2 (the last half)."""
    costs, prep = seq
    late = np.arange(len(costs)) >= len(costs) / 2
    return {
        "cost": float(costs.sum()),
        "tasks": float(len(costs)),
        "prep": float(prep),
        "late_cost": float(costs[late].sum()),
    }


def improvement(base: np.ndarray, other: np.ndarray) -> float:
    """100 (1 - sum(other) / sum(base)): the percentage by which ``other`` is cheaper."""
    return float(100.0 * (1.0 - np.sum(other) / np.sum(base)))


# -- tables from rows -------------------------------------------------------------------------
def sequence_costs(rows: dict[str, np.ndarray]) -> dict[str, dict[tuple[int, int], np.ndarray]]:
    """planner -> {(env, sequence): cost of each task in index order}."""
    return {p: {k: v[0] for k, v in d.items()} for p, d in sequences(rows).items()}


def sequences(rows: dict[str, np.ndarray]) -> dict[str, dict[tuple[int, int], tuple]]:
    """planner -> {(env, sequence): (cost of each task in index order, preparation cost)}."""
    costs: dict[str, dict[tuple[int, int], list]] = {}
    prep: dict[tuple[str, tuple[int, int]], float] = {}
    order = np.lexsort((rows["index"], rows["sequence"], rows["env"]))
    for i in order:
        p, key = rows["planner"][i], (int(rows["env"][i]), int(rows["sequence"][i]))
        costs.setdefault(p, {}).setdefault(key, []).append(int(rows["cost"][i]))
        prep[(p, key)] = prep.get((p, key), 0.0) + float(rows["prep_cost"][i])
    return {p: {k: (np.array(v), prep[(p, k)]) for k, v in d.items()} for p, d in costs.items()}


class Panels:
    """The :class:`Resampled` sums of every set of sequences a comparison needs, made once per
    set (so every comparison on the same sequences sees the same resampled units)."""

    def __init__(self, seqs: dict) -> None:
        self.seqs = seqs
        self._cache: dict[tuple, Resampled] = {}

    def over(self, *policies: str) -> Resampled | None:
        """The sequences all of ``policies`` ran, with every policy that ran all of them."""
        keys = sorted(set.intersection(*(set(self.seqs[p]) for p in policies)))
        if not keys:
            return None
        if tuple(keys) not in self._cache:
            covering = [p for p in self.seqs if set(keys) <= set(self.seqs[p])]
            self._cache[tuple(keys)] = Resampled(self.seqs, keys, covering)
        return self._cache[tuple(keys)]


def _pct(f):
    return lambda get: 100.0 * f(get)


# -- published figures ------------------------------------------------------------------------
def published_figures(domain: str) -> Mapping[str, Any] | None:
    """The optional ``published`` figures of the registered domain ``domain`` (or None):
    ``label``, ``source`` and ``avg_cost`` and/or ``improvement_pct`` ({policy: figure})."""
    return getattr(get_domain(domain), "published", None)


def published_entry(published: Mapping[str, Any] | None, p: str) -> dict[str, Any]:
    """Policy ``p``'s published figures: ``paper_avg_cost`` and ``paper_improvement_pct``
    (None where the source has none). Without ``improvement_pct`` the improvement over myopic
    is derived from ``avg_cost``, rounded to 0.1 as the paper's Table I would be."""
    avg = dict((published or {}).get("avg_cost") or {})
    given = (published or {}).get("improvement_pct")
    if p == "myopic":
        imp = None
    elif given is not None:
        imp = given.get(p)
    elif p in avg and avg.get("myopic"):
        imp = round(100 * (1 - avg[p] / avg["myopic"]), 1)
    else:
        imp = None
    return {"paper_avg_cost": avg.get(p), "paper_improvement_pct": imp}


def published_keys(domain: str, published: Mapping[str, Any] | None) -> dict[str, str]:
    """The summary's ``published_label`` and ``published_source``: none for the default domain
    (its summary.json stays byte-identical) or a domain without published figures."""
    if domain == DEFAULT_DOMAIN or not published:
        return {}
    return {
        "published_label": str(published.get("label") or PUBLISHED_LABEL),
        "published_source": str(published.get("source") or ""),
    }


def policy_entry(
    rows: dict[str, np.ndarray],
    panels: Panels,
    p: str,
    published: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Table I's row of policy ``p``: costs and intervals, improvement over myopic (plain, net of
    preparation, over the last half of each sequence), the published figures (``published``,
    :func:`published_entry`)."""
    own = panels.over(p)
    avg = own.stat(lambda get: get(p, "cost") / get(p, "tasks"))
    mask = rows["planner"] == p
    n_seq = own.sequences
    entry = {
        "planner": p,
        "label": label(p),
        "environments": own.environments,
        "sequences": n_seq,
        "tasks": int(mask.sum()),
        "avg_cost": avg["point"],
        "avg_cost_lo": avg["lo"],
        "avg_cost_hi": avg["hi"],
        "ci95": (avg["hi"] - avg["lo"]) / 2,
        **dict.fromkeys(IMPROVEMENT_KEYS),
        **published_entry(published, p),
        "seconds_per_task": float(rows["seconds"][mask].mean()),
        "candidates_per_task": float(rows["candidates"][mask].mean()),
        "single_candidate_fraction": float((rows["candidates"][mask] <= 1).mean()),
        "deviated_fraction": float(rows["deviated"][mask].mean()) if "deviated" in rows else None,
        "prep_cost_per_sequence": float(own.point[own.index[(p, "prep")]] / n_seq),
        "prep_seconds_per_sequence": float(rows["prep_seconds"][mask].sum() / n_seq),
        "total_seconds": float(rows["seconds"][mask].sum() + rows["prep_seconds"][mask].sum()),
    }
    if p != "myopic" and "myopic" in panels.seqs:
        entry.update(_improvements(panels, p))
    return entry


IMPROVEMENT_KEYS = (
    "improvement_pct",
    "improvement_lo",
    "improvement_hi",
    "improvement_seq_lo",
    "improvement_seq_hi",
    "net_improvement_pct",
    "net_improvement_lo",
    "net_improvement_hi",
    "late_improvement_pct",
    "late_improvement_lo",
    "late_improvement_hi",
)


def _improvements(panels: Panels, p: str) -> dict[str, Any]:
    """Improvements of ``p`` over myopic on the sequences both ran."""
    both = panels.over("myopic", p)
    if both is None:
        return {}
    m = "myopic"
    plain = both.stat(_pct(lambda get: 1 - get(p, "cost") / get(m, "cost")))
    net = both.stat(_pct(lambda get: 1 - (get(p, "cost") + get(p, "prep")) / get(m, "cost")))
    late = both.stat(_pct(lambda get: 1 - get(p, "late_cost") / get(m, "late_cost")))
    return {
        "improvement_pct": plain["point"],
        "improvement_lo": plain["lo"],
        "improvement_hi": plain["hi"],
        "improvement_seq_lo": plain["seq_lo"],
        "improvement_seq_hi": plain["seq_hi"],
        "net_improvement_pct": net["point"],
        "net_improvement_lo": net["lo"],
        "net_improvement_hi": net["hi"],
        "late_improvement_pct": late["point"],
        "late_improvement_lo": late["lo"],
        "late_improvement_hi": late["hi"],
        "myopic_same_sequences": float(both.point[both.index[(m, "cost")]] / _tasks(both, m)),
    }


def _tasks(r: Resampled, p: str) -> float:
    return float(r.point[r.index[(p, "tasks")]])


def oracle_fraction(panels: Panels) -> dict[str, Any] | None:
    """The fraction of oracle-ap's improvement that ap achieves, where all three ran."""
    names = ("myopic", "ap", "oracle-ap")
    if not all(p in panels.seqs for p in names):
        return None
    r = panels.over(*names)
    if r is None:
        return None
    frac = r.stat(
        lambda get: (
            (get("myopic", "cost") - get("ap", "cost"))
            / (get("myopic", "cost") - get("oracle-ap", "cost"))
        )
    )
    n_tasks = _tasks(r, "myopic")
    return {
        "environments": r.environments,
        "sequences": r.sequences,
        "myopic": float(r.point[r.index[("myopic", "cost")]] / n_tasks),
        "ap": float(r.point[r.index[("ap", "cost")]] / n_tasks),
        "oracle_ap": float(r.point[r.index[("oracle-ap", "cost")]] / n_tasks),
        "fraction": frac["point"],
        "lo": frac["lo"],
        "hi": frac["hi"],
        "seq_lo": frac["seq_lo"],
        "seq_hi": frac["seq_hi"],
    }


STATISTICS = {
    "unit": "sequence (environment, sequence index); every policy ran the same ones",
    "interval": "95 % percentile bootstrap, two-stage: environments with replacement, then "
    "sequences with replacement within each drawn environment; paired (the same resampled "
    "units for every policy of a comparison); undefined (null) for one environment",
    "sequence_interval": "the same over sequences alone, as if independent (improvement_seq_*, "
    "oracle_fraction.seq_*): narrower, kept for comparison only",
    "net_improvement": "100 (1 - (policy's task costs + its preparation cost) / myopic's task "
    "costs): preparation charged to the sequence",
    "late_improvement": "improvement over the tasks with index >= length / 2",
    "resamples": N_BOOT,
    "seed": BOOT_SEED,
}


def summarise(
    rows: dict[str, np.ndarray], published: Mapping[str, Any] | str | None = DEFAULT_DOMAIN
) -> dict[str, Any]:
    """Table I (one dict per policy) and the oracle fraction, from the result rows.

    ``published``: the figures shown beside ours (:func:`published_entry`), or the name of the
    domain whose ``published`` figures they are (default: the default domain's); None: none.
    """
    if isinstance(published, str):
        published = published_figures(published)
    panels = Panels(sequences(rows))
    policies = ordered(panels.seqs)
    table = [policy_entry(rows, panels, p, published) for p in policies]
    return {"statistics": STATISTICS, "table": table, "oracle_fraction": oracle_fraction(panels)}


def _fmt(x, digits: int = 1) -> str:
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{digits}f}"


def _ival(lo, hi, digits: int = 1, unit: str = " %") -> str:
    if lo is None or hi is None or not (np.isfinite(lo) and np.isfinite(hi)):
        return ""
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]{unit}"


def _with_ival(e: dict, key: str) -> str:
    if e.get(f"{key}_pct") is None:
        return ""
    ival = _ival(e.get(f"{key}_lo"), e.get(f"{key}_hi"), unit="")
    return f"{e[f'{key}_pct']:.1f} %" + (f" {ival}" if ival else "")


def table_header(label: str = PUBLISHED_LABEL) -> str:
    """The header row of Table I, the published-figure columns headed with ``label``."""
    return (
        "| Approach | Envs | Sequences | Avg cost / task | 95% CI | Improvement vs myopic | "
        "95% CI (environments) | 95% CI (sequences only) | Myopic on the same sequences | "
        f"{label} avg cost | {label} improvement | Prep cost / seq | Improvement net of prep | "
        "Improvement, last half | Candidates / task | Not myopic's choice | Time / task |"
    )


TABLE_HEADER = table_header()


def table_markdown(summary: dict[str, Any]) -> str:
    """Table I as markdown, every interval environment-level unless labelled otherwise; the
    published-figure columns headed with ``summary["published_label"]`` (default "Paper")."""
    label = summary.get("published_label") or PUBLISHED_LABEL
    header = table_header(label)
    lines = [header, "|---|" + "---:|" * (header.count("|") - 2)]
    for e in summary["table"]:
        imp = "" if e["improvement_pct"] is None else f"{e['improvement_pct']:.1f} %"
        paper_imp = "" if e["paper_improvement_pct"] is None else f"{e['paper_improvement_pct']} %"
        lines.append(
            f"| {e['label']} | {e['environments']} | {e['sequences']} | {_fmt(e['avg_cost'])} | "
            f"{_ival(e.get('avg_cost_lo'), e.get('avg_cost_hi'), unit='')} | {imp} | "
            f"{_ival(e['improvement_lo'], e['improvement_hi'])} | "
            f"{_ival(e.get('improvement_seq_lo'), e.get('improvement_seq_hi'))} | "
            f"{_fmt(e.get('myopic_same_sequences'))} | "
            f"{_fmt(e['paper_avg_cost'])} | {paper_imp} | "
            f"{_fmt(e['prep_cost_per_sequence'])} | {_with_ival(e, 'net_improvement')} | "
            f"{_with_ival(e, 'late_improvement')} | {_fmt(e['candidates_per_task'])} | "
            f"{_fmt(100 * (e['deviated_fraction'] or 0))} % | "
            f"{e['seconds_per_task'] * 1e3:.1f} ms |"
        )
    if summary.get("published_source"):
        lines += ["", f"{label} figures: {summary['published_source']}."]
    frac = summary.get("oracle_fraction")
    if frac:
        lines += ["", oracle_sentence(frac)]
    if summary.get("estimator"):
        lines += ["", estimator_sentence(summary["estimator"])]
    lines += [
        "",
        "Intervals: 95 % two-stage bootstrap (environments, then sequences within each; "
        f"{N_BOOT:,} resamples, seed {BOOT_SEED}); '(sequences only)' treats sequences as "
        "independent and is too narrow. Net of prep: preparation cost charged to the sequence. "
        "Last half: tasks with index >= length / 2.",
    ]
    return "\n".join(lines) + "\n"


def oracle_sentence(frac: dict[str, Any]) -> str:
    """The oracle fraction as one sentence."""
    f = frac["fraction"]  # None in summary.json, NaN before it is written (0 / 0)
    pct = "n/a" if f is None or not np.isfinite(f) else f"{100 * f:.0f} %"
    ival = _ival(*(None if x is None else 100 * x for x in (frac["lo"], frac["hi"])), digits=0)
    return (
        "Fraction of oracle-ap's improvement that ap achieves (on the "
        f"{plural(frac['environments'], 'environment')}, {frac['sequences']} sequences "
        f"where the oracle ran): {pct}"
        f"{f' (95 % CI {ival})' if ival else ''}; avg cost per task there: myopic "
        f"{frac['myopic']:.1f}, ap {frac['ap']:.1f}, oracle-ap {frac['oracle_ap']:.1f}."
    )


def estimator_quality(results: str | Path) -> dict[str, Any] | None:
    """The evaluated model's decision-level quality (``decisions`` of the ``.quality.json``
    beside its checkpoint, :mod:`antplan.learning.decisions`) and its kept epoch, or None."""
    from antplan.core.io import read_json
    from antplan.experiments.evaluate import load_config

    model = load_config(results).model
    path = Path(model).with_name(Path(model).stem + ".quality.json") if model else None
    if path is None or not path.is_file():
        return None
    data = read_json(path)
    dec = data.get("decisions") if isinstance(data, dict) else None
    if not isinstance(dec, dict):
        return None
    return {"best_epoch": data.get("best_epoch"), **dec}


def estimator_sentence(q: dict[str, Any]) -> str:
    """The decision-level quality as one sentence (issue 10)."""

    def f(key: str, fmt: str, scale: float = 1.0) -> str:
        return "n/a" if q.get(key) is None else format(scale * q[key], fmt)

    return (
        f"Estimator decisions (validation: {q.get('environments')} environments, "
        f"{q.get('multi_candidate_decisions')} decisions with |G_tau| > 1 along myopic "
        f"sequences): top-1 agreement with the exact choice {f('top1', '.0f', 100)} % (myopic "
        f"{f('myopic_top1', '.0f', 100)} %), mean regret {f('regret', '.1f')} against "
        f"{f('myopic_regret', '.1f')} for always keeping the myopic state (ratio "
        f"{f('regret_ratio', '.2f')}), within-decision Spearman "
        f"{f('spearman_within_decision_v_ap', '.2f')} of V_AP, within-environment Spearman "
        f"{f('spearman_within_env', '.2f')}; weights of epoch {q.get('best_epoch')}."
    )


CSV_KEYS = (
    "planner",
    "label",
    "environments",
    "sequences",
    "tasks",
    "avg_cost",
    "avg_cost_lo",
    "avg_cost_hi",
    "ci95",
    *IMPROVEMENT_KEYS,
    "paper_avg_cost",
    "paper_improvement_pct",
    "prep_cost_per_sequence",
    "prep_seconds_per_sequence",
    "seconds_per_task",
    "total_seconds",
    "candidates_per_task",
    "single_candidate_fraction",
    "deviated_fraction",
)


def table_csv(summary: dict[str, Any]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_KEYS)
    for e in summary["table"]:
        w.writerow(
            [
                ""
                if e.get(k) is None or (isinstance(e[k], float) and not np.isfinite(e[k]))
                else (round(e[k], 4) if isinstance(e[k], float) else e[k])
                for k in CSV_KEYS
            ]
        )
    return buf.getvalue()


# -- figures ----------------------------------------------------------------------------------
def _draw_lines(ax, costs, planners, title: str) -> None:
    for p in planners:
        m = np.array(list(costs[p].values()), dtype=np.float64)  # (sequences, length)
        env = np.array([k[0] for k in costs[p]])
        by_env = np.array([m[env == e].mean(axis=0) for e in np.unique(env)])
        x = np.arange(1, m.shape[1] + 1)
        mean = m.mean(axis=0)
        # the band is environment-level: the normal interval over per-environment means
        n = len(by_env)
        half = 1.96 * by_env.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else 0 * mean
        style = "--" if p.startswith("oracle") else "-"
        (line,) = ax.plot(x, mean, style, marker="o", ms=3, label=label(p))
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
    planners = ordered(costs)
    all_keys = set().union(*(set(v) for v in costs.values()))
    full = [p for p in planners if set(costs[p]) == all_keys]
    partial = [p for p in planners if p not in full]
    n_env = len({k[0] for k in all_keys})
    panels = 2 if partial else 1
    fig = Figure(figsize=(6.4 * panels, 4.2))
    ax = fig.add_subplot(1, panels, 1)
    _draw_lines(
        ax,
        costs,
        full,
        f"{n_env} environments, {len(all_keys)} sequences (95 % bands over environments)",
    )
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


def _deviations(rows: dict[str, np.ndarray], other: str) -> set[tuple[int, int, int]]:
    """(env, sequence, index) of every task where ``other`` deviated from the myopic plan."""
    if "deviated" not in rows:
        return set()
    mask = (rows["planner"] == other) & rows["deviated"].astype(bool)
    at = zip(rows["env"][mask], rows["sequence"][mask], rows["index"][mask], strict=True)
    return {(int(e), int(s), int(i)) for e, s, i in at}


def pick_decision(rows: dict[str, np.ndarray], other: str = "ap") -> tuple[int, int, int] | None:
    """The decision (env, sequence, task index i) that shows ``other`` avoiding a side effect.

    Myopic and ``other`` paid the same on every task before i and ``other`` deviated on none of
    them (so both start task i from the same state), ``other`` deviated on task i paying at least
    myopic's cost, and the saving on task i + 1 (myopic's cost minus ``other``'s) is the largest;
    ties go to the smallest (env, sequence, i). None if there is no such decision.
    """
    costs = sequence_costs(rows)
    if "myopic" not in costs or other not in costs:
        return None
    deviated = _deviations(rows, other)
    best, best_at = None, None
    for key in sorted(set(costs["myopic"]) & set(costs[other])):
        m, a = costs["myopic"][key], costs[other][key]
        for i in range(min(len(m), len(a)) - 1):
            at = (*key, i)
            if at in deviated and a[i] >= m[i]:
                saving = int(m[i + 1] - a[i + 1])
                if best is None or saving > best:
                    best, best_at = saving, at
            if at in deviated or m[i] != a[i]:
                break  # the two no longer share a state
    return best_at


@dataclass(frozen=True)
class Example:
    """The example figure's choice: ``other`` against myopic on tasks ``index`` and
    ``index + 1`` of one sequence; ``decision``: a deviation from a shared state
    (:func:`pick_decision`), else the first two tasks (:func:`pick_example`)."""

    other: str
    env: int
    sequence: int
    index: int
    decision: bool


def fallback_example(rows: dict[str, np.ndarray]) -> Example | None:
    """The first two tasks of :func:`pick_example`'s sequence, ap (else oracle-ap) vs myopic."""
    other = "ap" if "ap" in set(rows["planner"]) else "oracle-ap"
    key = pick_example(rows, other)
    return None if key is None else Example(other, key[0], key[1], 0, False)


def choose_example(rows: dict[str, np.ndarray]) -> Example | None:
    """The :func:`pick_decision` of ap, else of oracle-ap, else :func:`fallback_example`."""
    present = set(rows["planner"])
    for other in ("ap", "oracle-ap"):
        at = pick_decision(rows, other) if other in present else None
        if at is not None:
            return Example(other, *at, decision=True)
    return fallback_example(rows)


def state_before(env, run, i: int):
    """The state ``run`` starts task ``i`` from: after its preparation for the first task, else
    the settled end state of task ``i - 1`` (what happens between tasks, ``env.settle``)."""
    if i == 0:
        return run.preparation.state if run.preparation is not None else run.start
    return env.settle(run.decisions[i - 1].end_state)


def _run_panels(env, run, name: str, i: int) -> list:
    """Tasks ``i`` and ``i + 1`` of ``run``, each plan drawn on its start state, then the state
    the next task starts from."""
    from antplan.core.domain import Panel

    state, total, panels = state_before(env, run, i), 0, []
    for j in (i, i + 1):
        d = run.decisions[j]
        total += d.cost
        title = f"{LABELS[name]}: task {j + 1} '{run.tasks[j]}', cost {d.cost}"
        panels.append(Panel(state, d.actions, title))
        state = env.settle(d.end_state)
    panels.append(Panel(state, (), f"{LABELS[name]}: after tasks {i + 1}-{i + 2}, total {total}"))
    return panels


def _example_text(ex: Example, runs: dict) -> str:
    """summary["example"]: the policies, the sequence, the task index and why it was chosen."""
    where = f"{ex.other} vs myopic, environment {ex.env}, sequence {ex.sequence}, task index"
    if not ex.decision:
        return f"{where} {ex.index} (tasks 1-2: no deviation from a state shared with myopic)"
    m, o = runs["myopic"].decisions, runs[ex.other].decisions
    i = ex.index
    return (
        f"{where} {i}: from the same state {ex.other} deviates (cost {o[i].cost} against "
        f"{m[i].cost}) and saves {m[i + 1].cost - o[i + 1].cost} on task index {i + 1}"
    )


def example_png(results: str | Path, rows: dict[str, np.ndarray], path: str | Path) -> str | None:
    """Replay the :func:`choose_example` sequence for myopic and ap (or oracle-ap) and draw
    tasks i and i + 1 side by side: one row per policy, each plan drawn on its start state.

    A decision whose replay does not start both policies from the same state (it should, by
    determinism) gives way to :func:`fallback_example`. Returns the choice in words, or None.
    """
    from antplan.domains import domain_of
    from antplan.experiments.evaluate import load_config, replay

    ex = choose_example(rows)
    if ex is None:
        return None
    cfg = load_config(results)
    env, runs = replay(cfg, ex.env, ex.sequence, ("myopic", ex.other))
    i = ex.index
    if ex.decision and state_before(env, runs["myopic"], i) != state_before(env, runs[ex.other], i):
        log.warning("example: the replay of %s does not share a state before task index %d", ex, i)
        ex = fallback_example(rows)
        if ex is None:
            return None
        env, runs = replay(cfg, ex.env, ex.sequence, ("myopic", ex.other))
    panels = [
        p for name in ("myopic", ex.other) for p in _run_panels(env, runs[name], name, ex.index)
    ]
    domain_of(env).render_sequence(
        path,
        env,
        panels,
        columns=3,
        title=f"environment {ex.env}, sequence {ex.sequence}, tasks {ex.index + 1}-"
        f"{ex.index + 2} (task index {ex.index}): {LABELS['myopic']} (top) "
        f"vs {LABELS[ex.other]} (bottom)",
    )
    return _example_text(ex, runs)


# -- the whole report -------------------------------------------------------------------------
def write_report(results: str | Path, out: str | Path, example: bool = True) -> dict[str, Any]:
    """Write table.md, table.csv, summary.json, cost_by_index.png and example.png into ``out``."""
    from antplan.experiments.evaluate import load_config, load_rows

    out = Path(out)
    rows = load_rows(results)
    domain = load_config(results).domain
    published = published_figures(domain)
    summary = {**summarise(rows, published), **published_keys(domain, published)}
    try:
        summary["estimator"] = estimator_quality(results)
    except AntplanError as exc:  # a damaged quality file: the rest still stands
        log.warning("no estimator quality (%s)", exc)
        summary["estimator"] = None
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
    summary = json_finite(summary)
    write_json_atomic(out / "summary.json", summary)
    return summary


def json_finite(obj: Any) -> Any:
    """``obj`` with every NaN or infinite float replaced by None (JSON has neither; e.g. the
    interval of a single sequence is undefined)."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_finite(v) for v in obj]
    return obj
