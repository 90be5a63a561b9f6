"""The ablation of issue 15: where anticipation pays, over a world field x candidate generators.

For every value of one world configuration field (the domain's ``ablation_axis``; the
blockworld: ``cost_scale`` 0.25, 1, 5, 25) the pipeline of :mod:`~antplan.experiments.reproduce`
runs at a named size into ``OUT/<field>-<value>/``: data sets and an estimator trained under
that world, then one evaluation per candidate generator (``results-<generator>/``, policies
myopic, ap and oracle-ap on the same environments and sequences). ``OUT/ablation.json`` lists
the cells; :func:`write_ablation_report` reads the runs and writes ``ablation.md``,
``ablation.json`` (all numbers) and ``ablation_gain.png`` (gain against the field, from the
runs). Every stage resumes like ``reproduce``.

Each cell gives, for oracle-ap and learned A.P., the improvement over myopic with its
environment-level 95 % interval (:class:`~antplan.experiments.report.Resampled`, the report's
two-stage bootstrap), the fraction of the oracle's gain the learned version reaches (with its
interval), candidates and milliseconds per decision; and, per generator other than ``alg1``,
the paired improvement of each policy over the same policy with Alg. 1's candidates (the same
sequences: the seeds do not depend on the generator).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.io import file_sha256, read_json, write_json_atomic, write_text_atomic
from antplan.domains import DEFAULT_DOMAIN, get_domain
from antplan.experiments.execution import Progress
from antplan.experiments.reproduce import SCALES, Scale

log = logging.getLogger(__name__)

MANIFEST = "ablation.json"
MANIFEST_SCHEMA = "antplan.ablation"
POLICIES = ("myopic", "ap", "oracle-ap")
GENERATORS = ("alg1", "wide:1", "clear:1")
SIZES: dict[str, Scale] = {
    "smoke": replace(SCALES["smoke"], policies=POLICIES, prep_iterations=0),
    "small": replace(
        SCALES["small"],
        eval_envs=(20000, 20016),
        oracle_envs=None,
        policies=POLICIES,
        prep_iterations=0,
        budget_s=900,
    ),
    "paper": replace(SCALES["paper"], policies=POLICIES, prep_iterations=0),
}
"""Sizes of ``antplan ablation --scale``: reproduce's, with the ablation's three policies
(``small``: 16 evaluation environments, the oracle on all of them)."""


@dataclass(frozen=True)
class AblationConfig:
    """What :func:`run_ablation` runs: the sizes, the field and its values, the generators."""

    scale: Scale
    field: str
    values: tuple[float, ...]
    generators: tuple[str, ...] = GENERATORS
    seed: int = 0
    domain: str = DEFAULT_DOMAIN

    def __post_init__(self) -> None:
        from antplan.anticipation.planners import candidate_generator

        gens = tuple(candidate_generator(self.domain, g) for g in self.generators)
        if not gens or len(set(gens)) != len(gens) or not self.values:
            raise AntplanError("ablation: needs distinct generators and at least one value")
        object.__setattr__(self, "generators", gens)
        for v in self.values:
            self.world(v)  # the domain checks every value before any work

    def world(self, value: float):
        """The domain's default world with :attr:`field` set to ``value`` (checked)."""
        domain = get_domain(self.domain)
        data = domain.default_config().to_json()
        if self.field not in data:
            raise AntplanError(
                f"ablation field '{self.field}': not a world config field (known: "
                f"{', '.join(data)})"
            )
        try:
            return domain.config_from_json({**data, self.field: value})
        except AntplanError as exc:
            raise AntplanError(f"ablation {self.field}={value:g}: {exc}") from None

    def folder(self, out: Path, value: float) -> Path:
        return out / f"{self.field}-{value:g}"


def default_axis(domain: str) -> tuple[str, tuple[float, ...]]:
    """The field and values a domain ablates by default (its ``ablation_axis``)."""
    axis = getattr(get_domain(domain), "ablation_axis", None)
    if axis is None:
        raise AntplanError(f"domain {domain}: declares no ablation axis; name a field and values")
    return axis[0], tuple(float(v) for v in axis[1])


def results_name(generator: str) -> str:
    return "results-" + generator.replace(":", "-")


def _evaluate(cfg: AblationConfig, run: Path, world, generator: str, parallel, progress):
    from antplan.experiments.datagen import resolve_backend
    from antplan.experiments.evaluate import ExperimentConfig, run_evaluation

    s, model = cfg.scale, run / "model.pt"
    exp = ExperimentConfig(
        envs=s.eval_envs,
        sequences=s.sequences,
        length=s.length,
        policies=s.policies,
        model=str(model.resolve()),
        model_sha256=file_sha256(model),
        seed=cfg.seed,
        oracle_envs=s.oracle_envs,
        prep_iterations=s.prep_iterations,
        backend=resolve_backend(None, cfg.domain),
        world=world.to_json(),
        domain=cfg.domain,
        candidates=generator,
    )
    t0 = time.perf_counter()
    summary = run_evaluation(exp, run / results_name(generator), **parallel, progress=progress)
    log.info("%s %s: %s", run.name, generator, summary)
    return time.perf_counter() - t0


def run_ablation(
    cfg: AblationConfig,
    out: str | Path,
    workers: int | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run (or resume) every cell of ``cfg`` into ``out``; write and return the report."""
    from antplan.experiments.reproduce import _datagen_stage, _train_stage

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers if workers is not None else cfg.scale.workers
    parallel = {"workers": workers, "scheduler": None, "scheduler_timeout": None}
    cells, timings = [], {}
    for value in cfg.values:
        run, world = cfg.folder(out, value), cfg.world(value)
        t0 = time.perf_counter()
        _datagen_stage(cfg.scale, run, cfg.domain, parallel, progress, world=world)
        _train_stage(cfg.scale, run, cfg.seed)
        timings[f"{run.name}/data+train"] = time.perf_counter() - t0
        for gen in cfg.generators:
            timings[f"{run.name}/{gen}"] = _evaluate(cfg, run, world, gen, parallel, progress)
            where = f"{run.name}/{results_name(gen)}"
            cells.append({"value": value, "generator": gen, "results": where})
    write_json_atomic(
        out / MANIFEST,
        {
            "schema": MANIFEST_SCHEMA,
            "version": 1,
            "scale": cfg.scale.name,
            "field": cfg.field,
            "domain": cfg.domain,
            "cells": cells,
        },
    )
    old = out / "timings.json"  # a resumed run adds its seconds to the earlier runs'
    if old.is_file():
        earlier = read_json(old)
        timings = {k: timings[k] + float(earlier.get(k, 0.0)) for k in timings}
    write_json_atomic(old, timings)
    return write_ablation_report(out, out / "report")


# -- the report -------------------------------------------------------------------------------
def read_manifest(folder: str | Path) -> dict[str, Any]:
    """``ablation.json`` of an ablation folder, checked."""
    path = Path(folder) / MANIFEST
    doc = read_json(path)
    if not isinstance(doc, dict) or doc.get("schema") != MANIFEST_SCHEMA:
        raise AntplanError(f"{path}: not an antplan ablation (schema {MANIFEST_SCHEMA})")
    return doc


def _policy_cell(rows, panels, p: str) -> dict[str, Any]:
    """One policy's numbers in one cell: improvement over myopic with its interval,
    candidates and milliseconds per decision."""
    from antplan.experiments.report import _pct

    r = panels.over("myopic", p)
    imp = r.stat(_pct(lambda get: 1 - get(p, "cost") / get("myopic", "cost")))
    mask = rows["planner"] == p
    return {
        "improvement": {k: imp[k] for k in ("point", "lo", "hi")},
        "environments": r.environments,
        "sequences": r.sequences,
        "candidates_per_decision": float(rows["candidates"][mask].mean()),
        "ms_per_decision": float(1e3 * rows["seconds"][mask].mean()),
    }


def summarise_cell(folder: Path) -> tuple[dict[str, Any], dict]:
    """The numbers of one results folder, and its per-sequence sums (for paired contrasts)."""
    from antplan.experiments.evaluate import load_rows
    from antplan.experiments.report import Panels, oracle_fraction, sequences

    rows = load_rows(folder)
    seqs = sequences(rows)
    panels = Panels(seqs)
    cell = {p: _policy_cell(rows, panels, p) for p in ("ap", "oracle-ap") if p in seqs}
    frac = oracle_fraction(panels)
    cell["fraction"] = (
        None if frac is None else {"point": frac["fraction"], "lo": frac["lo"], "hi": frac["hi"]}
    )
    return cell, seqs


def paired_contrast(base: dict, other: dict, p: str) -> dict[str, float]:
    """100 (1 - cost of ``p`` in ``other`` / cost of ``p`` in ``base``) over the sequences
    both ran, with its environment-level interval (the same units resampled for both)."""
    from antplan.experiments.report import Panels, _pct

    merged = {"base": base[p], "other": other[p]}
    r = Panels(merged).over("base", "other")
    return r.stat(_pct(lambda get: 1 - get("other", "cost") / get("base", "cost")))


def summarise_ablation(folder: str | Path) -> dict[str, Any]:
    """Every cell of an ablation folder: the policies' numbers and the paired contrasts
    against the same value's ``alg1`` cell (when it ran)."""
    folder = Path(folder)
    doc = read_manifest(folder)
    cells, sums = [], {}
    for c in doc["cells"]:
        numbers, seqs = summarise_cell(folder / c["results"])
        sums[(c["value"], c["generator"])] = seqs
        cells.append({"value": c["value"], "generator": c["generator"], **numbers})
    for cell in cells:
        base = sums.get((cell["value"], "alg1"))
        if base is None or cell["generator"] == "alg1":
            continue
        other = sums[(cell["value"], cell["generator"])]
        cell["vs_alg1"] = {
            p: {
                k: v
                for k, v in paired_contrast(base, other, p).items()
                if k in ("point", "lo", "hi")
            }
            for p in ("ap", "oracle-ap")
            if p in other
        }
    return {"field": doc["field"], "scale": doc.get("scale"), "cells": cells}


def _finite(x) -> bool:
    return x is not None and bool(np.isfinite(x))


def _iv(d: dict | None, digits: int = 1, scale: float = 1.0) -> str:
    """``point [lo, hi]`` of a ``{point, lo, hi}`` dict (empty without a point)."""
    if not d or not _finite(d.get("point")):
        return ""
    text = f"{scale * d['point']:.{digits}f}"
    if _finite(d.get("lo")) and _finite(d.get("hi")):
        text += f" [{scale * d['lo']:.{digits}f}, {scale * d['hi']:.{digits}f}]"
    return text


HEADER = (
    "| {field} | generator | oracle-ap vs myopic, % | A.P. vs myopic, % | A.P. / oracle gain, "
    "% | oracle-ap vs its alg1, % | A.P. vs its alg1, % | candidates / decision (A.P.) | "
    "ms / decision (A.P., oracle-ap) |"
)


def ablation_markdown(summary: dict[str, Any]) -> str:
    """The ablation table: one row per (value, generator), intervals environment-level."""
    head = HEADER.format(field=summary["field"])
    lines = [head, "|---|---|" + "---:|" * (head.count("|") - 3)]
    for c in summary["cells"]:
        ap, oracle, vs = c.get("ap", {}), c.get("oracle-ap", {}), c.get("vs_alg1", {})
        ms = f"{ap.get('ms_per_decision', float('nan')):.1f}, "
        ms += f"{oracle.get('ms_per_decision', float('nan')):.1f}"
        lines.append(
            f"| {c['value']:g} | {c['generator']} | {_iv(oracle.get('improvement'))} | "
            f"{_iv(ap.get('improvement'))} | "
            f"{_iv(c.get('fraction'), 0, 100)} | {_iv(vs.get('oracle-ap'))} | "
            f"{_iv(vs.get('ap'))} | {ap.get('candidates_per_decision', float('nan')):.1f} | "
            f"{ms} |"
        )
    return "\n".join(lines) + "\n\n" + NOTE + "\n"


NOTE = (
    "Improvements: 100 (1 - policy's summed cost / myopic's) over the same sequences; "
    '"vs its alg1": the same policy with Alg. 1\'s candidates on the same sequences (paired). '
    "Brackets: 95 % environment-level intervals (two-stage bootstrap: environments, then "
    "sequences within each; 10,000 resamples, seed 0). A.P. / oracle gain: (myopic - ap) / "
    "(myopic - oracle-ap) in summed cost, undefined where the oracle gains nothing."
)


def gain_png(summary: dict[str, Any], path: str | Path) -> None:
    """Improvement over myopic against the field's value, one line per (policy, generator),
    95 % environment-level intervals as error bars: drawn from the summary of the runs."""
    from matplotlib.figure import Figure

    from antplan.core.io import atomic_path

    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    values = sorted({c["value"] for c in summary["cells"]})
    gens = list(dict.fromkeys(c["generator"] for c in summary["cells"]))
    for p, style, label in (("oracle-ap", "--", "oracle"), ("ap", "-", "A.P.")):
        for gen in gens:
            pts = [c for c in summary["cells"] if c["generator"] == gen and p in c]
            pts = [c for c in pts if _finite(c[p]["improvement"]["point"])]
            if not pts:
                continue
            x = np.array([c["value"] for c in pts])
            imp = [c[p]["improvement"] for c in pts]
            y = np.array([d["point"] for d in imp])
            lo = np.array([d["lo"] if _finite(d["lo"]) else d["point"] for d in imp])
            hi = np.array([d["hi"] if _finite(d["hi"]) else d["point"] for d in imp])
            ax.errorbar(
                x,
                y,
                yerr=[y - lo, hi - y],
                fmt=style,
                marker="o",
                ms=3,
                capsize=2,
                color=f"C{gens.index(gen)}",
                label=f"{label}, {gen}",
            )
    if values and min(values) > 0 and max(values) / min(values) >= 10:
        ax.set_xscale("log")
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel(summary["field"])
    ax.set_ylabel("improvement over myopic, %")
    title = f"gain against {summary['field']} (95 % environment-level intervals)"
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=150, bbox_inches="tight")


REPORT_FILES = ("ablation.md", "ablation.json", "ablation_gain.png")


def write_ablation_report(folder: str | Path, out: str | Path) -> dict[str, Any]:
    """Write ``ablation.md``, ``ablation.json`` and ``ablation_gain.png`` into ``out``."""
    from antplan.experiments.report import json_finite

    out = Path(out)
    summary = json_finite(summarise_ablation(folder))
    timings = Path(folder) / "timings.json"
    summary["timings"] = read_json(timings) if timings.is_file() else None
    title = f"# Ablation: {summary['field']} x candidate generators ({summary['scale']} sizes)"
    write_text_atomic(out / "ablation.md", title + "\n\n" + ablation_markdown(summary))
    write_json_atomic(out / "ablation.json", summary)
    gain_png(summary, out / "ablation_gain.png")
    return summary
