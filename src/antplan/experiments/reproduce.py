"""``antplan reproduce``: the whole pipeline at a named scale (see docs/results.md).

Stages, each skipped when its output is complete (so an interrupted run resumes):

1. ``data/train`` and ``data/test``: labelled states (``antplan datagen``; resumable per shard).
2. ``model.pt``: the estimator (``antplan train``), skipped once the checkpoint exists.
3. ``results/``: the evaluation (:mod:`antplan.experiments.evaluate`; resumable per environment).
4. ``report/``: Table I, the figures and summary.json (:mod:`antplan.experiments.report`).

The sizes of every scale are in :data:`SCALES`; the stages run through the same code paths as the
individual commands.
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from antplan.core.errors import AntplanError
from antplan.core.io import write_json_atomic

ALL_PLANNERS = ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep")


@dataclass(frozen=True)
class Scale:
    """The sizes of one ``antplan reproduce --scale`` run."""

    name: str
    """Scale name (``smoke``, ``small`` or ``paper``)."""
    train_envs: tuple[int, int]
    """Training environment seeds [start, stop) (training seeds are 0-9999)."""
    test_envs: tuple[int, int]
    """Held-out test (validation) environment seeds (10000-19999)."""
    states: int
    """Random labelled states per training/test environment (the paper: 200)."""
    epochs: int
    """Training epochs (the paper: 10)."""
    eval_envs: tuple[int, int]
    """Evaluation environment seeds (20000+)."""
    sequences: int
    """Task sequences per evaluation environment (the paper: 100)."""
    length: int
    """Tasks per sequence (the paper: 10)."""
    prep_iterations: int
    """Preparation hill-climbing rounds (the paper: 200)."""
    oracle_envs: int | None
    """Oracle planners run on the first K evaluation environments (None: all)."""
    planners: tuple[str, ...] = ALL_PLANNERS
    """Planners evaluated."""
    budget_s: int = 0
    """The wall-time target on the 2-core reference machine (documentation, not enforced)."""
    workers: int | None = None
    """Default worker processes (None: the number of cores; 1: in this process, which is
    faster when the work is smaller than starting workers)."""


SCALES: dict[str, Scale] = {
    "smoke": Scale(
        "smoke",
        (0, 6),
        (10000, 10002),
        30,
        2,
        (20000, 20002),
        3,
        4,
        20,
        None,
        budget_s=60,
        workers=1,
    ),
    "small": Scale(
        "small", (0, 40), (10000, 10010), 100, 5, (20000, 20008), 20, 10, 200, 4, budget_s=300
    ),
    "paper": Scale(
        "paper", (0, 250), (10000, 10150), 200, 10, (20000, 20032), 100, 10, 200, 8, budget_s=1800
    ),
}


def _cli(argv: list[str]) -> None:
    from antplan.cli import main

    print(f"antplan reproduce: antplan {' '.join(argv)}", file=sys.stderr)
    code = main(argv)
    if code != 0:
        raise AntplanError(f"stage 'antplan {argv[0]}' failed with exit status {code}")


def reproduce(
    scale: Scale,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Run (or resume) every stage of ``scale`` into ``out``; return the report summary."""
    from antplan.commands.evaluate import run_experiment
    from antplan.experiments.datagen import resolve_planner
    from antplan.experiments.evaluate import ExperimentConfig, file_sha256
    from antplan.experiments.report import write_report

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers if workers is not None or scheduler else scale.workers
    write_json_atomic(out / "scale.json", {**asdict(scale), "seed": seed})
    timings: dict[str, float] = {}
    par = (["--workers", str(workers)] if workers else []) + (
        ["--scheduler", scheduler] if scheduler else []
    )

    t = time.perf_counter()
    for split, envs in (("train", scale.train_envs), ("test", scale.test_envs)):
        folder = out / "data" / split
        if not (folder / "manifest.json").exists():
            _cli(
                [
                    "datagen",
                    "--envs",
                    f"{envs[0]}:{envs[1]}",
                    "--states",
                    str(scale.states),
                    "-o",
                    str(folder),
                    *par,
                ]
            )
    timings["datagen"] = time.perf_counter() - t

    t = time.perf_counter()
    model = out / "model.pt"
    if not model.exists():
        _cli(
            [
                "train",
                str(out / "data" / "train"),
                "--val",
                str(out / "data" / "test"),
                "-o",
                str(model),
                "--epochs",
                str(scale.epochs),
                "--seed",
                str(seed),
            ]
        )
    timings["train"] = time.perf_counter() - t

    t = time.perf_counter()
    cfg = ExperimentConfig(
        envs=scale.eval_envs,
        sequences=scale.sequences,
        length=scale.length,
        planners=scale.planners,
        model=str(model.resolve()),
        model_sha256=file_sha256(model),
        seed=seed,
        oracle_envs=scale.oracle_envs,
        prep_iterations=scale.prep_iterations,
        backend=resolve_planner(None),
    )
    run_experiment(cfg, out / "results", workers=workers, scheduler=scheduler)
    timings["evaluate"] = time.perf_counter() - t

    t = time.perf_counter()
    summary = write_report(out / "results", out / "report")
    timings["report"] = time.perf_counter() - t
    write_json_atomic(out / "timings.json", timings)
    print(
        f"antplan reproduce: scale {scale.name} in {out}: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in timings.items()),
        file=sys.stderr,
    )
    return summary
