"""``antplan reproduce``: the whole pipeline at a named scale (see docs/results.md).

Stages, each skipped when its output is complete (so an interrupted run resumes):

1. ``data/train`` and ``data/test``: labelled states (:func:`~antplan.experiments.datagen.
   run_datagen`; resumable per shard).
2. ``model.pt``: the estimator (:func:`antplan.learning.train.train`), skipped once the
   checkpoint exists.
3. ``results/``: the evaluation (:func:`~antplan.experiments.evaluate.run_evaluation`;
   resumable per environment).
4. ``report/``: Table I, the figures and summary.json (:mod:`antplan.experiments.report`).

The sizes of every scale are in :data:`SCALES`. The stages are the library functions the
individual commands call (never the command line itself); messages go to the ``antplan.*``
loggers and shard progress to the ``progress`` callback.
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from antplan.anticipation.planners import POLICY_NAMES
from antplan.core.errors import AntplanError
from antplan.core.io import file_sha256, write_json_atomic
from antplan.domains import DEFAULT_DOMAIN
from antplan.experiments.execution import Progress

log = logging.getLogger(__name__)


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
    policies: tuple[str, ...] = POLICY_NAMES
    """Sequence policies evaluated (``planners`` in ``scale.json``)."""
    budget_s: int = 0
    """The wall-time target on the 2-core reference machine (documentation, not enforced)."""
    workers: int | None = None
    """Default worker processes (None: the number of cores; 1: in this process, which is
    faster when the work is smaller than starting workers)."""
    task_mix: str = "ptau"
    """How a sequence's tasks are drawn (``ExperimentConfig.task_mix``)."""
    prep_method: str = "hill-climb"
    """Preparation method of the prep policies (``ExperimentConfig.prep_method``);
    ``prep_iterations`` counts its rounds or steps."""
    decision_envs: int = 16
    """Validation environments of the decision-level quality (``TrainConfig``)."""
    decision_sequences: int = 5
    """Myopic sequences per environment of the decision-level quality."""
    decision_length: int = 10
    """Tasks per sequence of the decision-level quality."""
    candidates: str = "alg1"
    """The A.P. policies' candidate generator (``--candidates`` overrides it)."""
    ap_weight: float = 1.0
    """w of the A.P. policies' cost + w V (``--ap-weight`` overrides it; the paper: 1)."""
    accept: str = "all"
    """The A.P. policies' acceptance rule (``--accept``; :data:`~antplan.anticipation.
    planners.ACCEPT_RULES`)."""


_LEFT_OUT = {
    "task_mix": "ptau",
    "prep_method": "hill-climb",
    "decision_envs": 16,
    "decision_sequences": 5,
    "decision_length": 10,
    "candidates": "alg1",
    "ap_weight": 1.0,
    "accept": "all",
}
"""Scale fields left out of ``scale.json`` at these values (older run folders stay the same)."""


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
        "paper",
        (0, 250),
        (10000, 10150),
        200,
        10,
        (20000, 20032),
        100,
        10,
        200,
        None,  # the oracles on all 32 (issue 10: the oracle fraction needs 16 or more)
        budget_s=1800,
    ),
}


def scale_for(name: str, domain: str = DEFAULT_DOMAIN) -> Scale:
    """The sizes of scale ``name`` in ``domain``: :data:`SCALES`, with the domain's own
    ``reproduce_scales[name]`` overrides (field -> value; a domain without them: as is)."""
    from antplan.domains import get_domain

    if name not in SCALES:
        raise AntplanError(f"scale '{name}': expected one of {', '.join(SCALES)}")
    own = (getattr(get_domain(domain), "reproduce_scales", None) or {}).get(name, {})
    known = {f.name for f in fields(Scale)} - {"name"}
    unknown = sorted(set(own) - known)
    if unknown:
        raise AntplanError(f"{domain} reproduce_scales.{name}: unknown fields {unknown}")
    own = {k: tuple(v) if isinstance(v, list) else v for k, v in own.items()}
    return replace(SCALES[name], **own)


def _check_ap(scale: Scale) -> None:
    """The scale's A.P. weight and acceptance rule, before any stage starts."""
    from antplan.anticipation.planners import ACCEPT_RULES, parse_policy
    from antplan.experiments.execution import ConfigError

    w = scale.ap_weight
    if isinstance(w, bool) or not isinstance(w, int | float) or not 0 < w < 1e6:
        raise ConfigError("ap_weight", w, "expected a number above 0 (at most 1e6)")
    if scale.accept not in ACCEPT_RULES:
        raise ConfigError("accept", scale.accept, f"expected one of {', '.join(ACCEPT_RULES)}")
    for p in scale.policies:
        parse_policy(p)


def scale_json(scale: Scale, seed: int) -> dict[str, Any]:
    """``scale.json``: the scale's sizes (``policies`` under its old key ``planners``) and seed;
    the fields of :data:`_LEFT_OUT` only where they differ from it."""
    data = {("planners" if k == "policies" else k): v for k, v in asdict(scale).items()}
    for key, default in _LEFT_OUT.items():
        if data[key] == default:
            del data[key]
    return {**data, "seed": seed}


def _datagen_stage(
    scale: Scale,
    out: Path,
    domain: str,
    parallel: dict,
    progress: Progress | None,
    state_source: str = "random",
    world: Any = None,
) -> None:
    """Both data sets; a finished one is only verified (a damaged shard is made again)."""
    from antplan.experiments.datagen import DatagenConfig, resolve_backend, run_datagen

    for split, envs in (("train", scale.train_envs), ("test", scale.test_envs)):
        folder = out / "data" / split
        log.info("datagen of environments %d:%d x %d states into %s", *envs, scale.states, folder)
        cfg = DatagenConfig(
            seeds=range(*envs),
            states=scale.states,
            backend=resolve_backend(None, domain),
            domain=domain,
            state_source=state_source,
            world=world,
        )
        summary = run_datagen(cfg, folder, **parallel, progress=progress)
        log.info("datagen: %s", summary)


def _train_stage(scale: Scale, out: Path, seed: int) -> Path:
    from antplan.learning.train import TrainConfig, train

    model = out / "model.pt"
    if not model.exists():
        log.info("training %d epochs into %s", scale.epochs, model)
        config = TrainConfig(
            train=str(out / "data" / "train"),
            output=str(model),
            val=str(out / "data" / "test"),
            epochs=scale.epochs,
            seed=seed,
            decision_envs=scale.decision_envs,
            decision_sequences=scale.decision_sequences,
            decision_length=scale.decision_length,
            decision_candidates=scale.candidates,
            decision_weight=scale.ap_weight,
        )
        train(config, log=logging.getLogger("antplan.learning.train").info)
    else:
        log.info("train: skipped, %s exists from an earlier run (delete it to retrain)", model)
    return model


def _evaluate_stage(
    scale: Scale,
    out: Path,
    model: Path,
    seed: int,
    domain: str,
    parallel: dict,
    progress,
    world: Any = None,
) -> None:
    from antplan.experiments.datagen import resolve_backend
    from antplan.experiments.evaluate import ExperimentConfig, run_evaluation

    cfg = ExperimentConfig(
        envs=scale.eval_envs,
        sequences=scale.sequences,
        length=scale.length,
        policies=scale.policies,
        model=str(model.resolve()),
        model_sha256=file_sha256(model),
        seed=seed,
        oracle_envs=scale.oracle_envs,
        prep_iterations=scale.prep_iterations,
        backend=resolve_backend(None, domain),
        domain=domain,
        world=world.to_json() if world is not None else None,
        candidates=scale.candidates,
        task_mix=scale.task_mix,
        prep_method=scale.prep_method,
        ap_weight=scale.ap_weight,
        accept=scale.accept,
    )
    summary = run_evaluation(cfg, out / "results", **parallel, progress=progress)
    log.info("evaluate: %s", summary)


def reproduce(
    scale: Scale,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    seed: int = 0,
    domain: str = DEFAULT_DOMAIN,
    progress: Progress | None = None,
    scheduler_timeout: float | None = None,
    state_source: str = "random",
    world: Any = None,
    candidates: str | None = None,
    ap_weight: float | None = None,
    accept: str | None = None,
) -> dict[str, Any]:
    """Run (or resume) every stage of ``scale`` into ``out``; return the report summary.

    ``world`` is the domain's world configuration (None: its default) for the data sets, hence
    the model's training record, and the evaluation; recorded in ``scale.json`` when given.

    ``candidates``, ``ap_weight``, ``accept``: the A.P. policies' generator, weight and
    acceptance rule (None: the scale's; in ``scale.json`` unless the paper's).
    ``state_source`` is where the labelled states come from (datagen's ``state_source``;
    recorded in ``scale.json`` unless it is the default ``random``).

    ``workers`` defaults to the scale's (unless a Dask ``scheduler`` is given, where
    ``scheduler_timeout`` bounds the wait for a worker); ``progress`` hears of every shard of
    the datagen and evaluate stages.
    """
    from antplan.experiments.report import write_report

    given = {"candidates": candidates, "ap_weight": ap_weight, "accept": accept}
    scale = replace(scale, **{k: v for k, v in given.items() if v is not None})
    _check_ap(scale)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers if workers is not None or scheduler else scale.workers
    parallel = {"workers": workers, "scheduler": scheduler, "scheduler_timeout": scheduler_timeout}
    extra = {} if domain == DEFAULT_DOMAIN else {"domain": domain}
    extra.update({} if state_source == "random" else {"state_source": state_source})
    extra.update({} if world is None else {"world": world.to_json()})
    write_json_atomic(out / "scale.json", {**scale_json(scale, seed), **extra})
    timings: dict[str, float] = {}

    t = time.perf_counter()
    _datagen_stage(scale, out, domain, parallel, progress, state_source, world)
    timings["datagen"] = time.perf_counter() - t

    t = time.perf_counter()
    model = _train_stage(scale, out, seed)
    timings["train"] = time.perf_counter() - t

    t = time.perf_counter()
    _evaluate_stage(scale, out, model, seed, domain, parallel, progress, world)
    timings["evaluate"] = time.perf_counter() - t

    t = time.perf_counter()
    summary = write_report(out / "results", out / "report")
    timings["report"] = time.perf_counter() - t
    write_json_atomic(out / "timings.json", timings)
    said = ", ".join(f"{k} {v:.1f} s" for k, v in timings.items())
    log.info("scale %s in %s: %s", scale.name, out, said)
    return summary
