"""Training the anticipatory-cost GNN (paper V-C): MAE loss, Adam, lr 0.01, batch 8, 10 epochs.

The model predicts ``V_AP(s) / target_scale`` (``target_scale`` = the training mean of V_AP when
``normalise_target``, else 1), which keeps the loss near 1 at the start whatever the cost units;
every reported MAE is converted back to cost units. Training is deterministic for a seed: the
data order comes from a seeded ``torch.Generator``, initialisation from ``torch.manual_seed``,
and the computation runs on ``threads`` (default 1) intra-op threads.

Outputs next to ``output`` (e.g. ``model.pt``): the checkpoint, ``model.config.json`` (this
TrainConfig), ``model.curve.csv`` (per-epoch train/validation MAE), ``model.curve.png`` and
``model.quality.json`` (the report of :func:`antplan.learning.metrics.quality_report` and the
decision-level figures of :mod:`antplan.learning.decisions`, both for the kept weights on the
validation set).

The architecture is a choice (``arch``, ``pool``, ``widths``, ``edge_features``; model.py):
the paper's model by default. Fields at their default values are left out of the JSON
(:meth:`TrainConfig.to_json`), so the paper's run writes the bytes it wrote before they existed.

The schedule is the paper's (``epochs`` passes); with a validation set the weights kept are
those of the epoch with the lowest validation MAE (``best_epoch`` in the checkpoint's ``train``
record and in the quality report), without one those of the last epoch.

The steps run on a training engine (``engine``; engine.py): ``native`` (the default) computes the
SAGE model's steps in C++, ``pyg`` (the reference, and what every other architecture uses) runs
the PyG model with autograd; the mathematics is the same, and the kept weights are loaded back
into the AntModel before anything is saved or reported.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from antplan.core.candidates import parse_generator
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path, write_json_atomic, write_text_atomic
from antplan.domains import get_domain
from antplan.learning.checkpoint import TRAIN_DEFAULTS, save_checkpoint
from antplan.learning.dataset import GraphSet, load_graphs
from antplan.learning.engine import ENGINES, Progress, engine_for, predict
from antplan.learning.metrics import quality_report
from antplan.learning.model import ARCHS, POOLS, AntModel, ModelConfig

__all__ = ["TrainConfig", "predict", "train"]


@dataclass
class TrainConfig:
    """Everything that determines a training run (saved in the checkpoint and as JSON)."""

    train: str
    """Training data set folder (``manifest.json`` + ``shards/``)."""
    output: str
    """Checkpoint path; the CSV, PNG and JSON reports are written beside it."""
    val: str | None = None
    """Validation data set folder (held-out test environments); None = no validation."""
    epochs: int = 10
    """Passes over the training set (the paper: 10)."""
    batch_size: int = 8
    """Graphs per optimizer step (the paper: 8)."""
    lr: float = 0.01
    """Adam learning rate, fixed (the paper: 0.01)."""
    hidden: int = 32
    """Width of the SAGEConv layers (see docs/learning.md for 32 vs 64)."""
    seed: int = 0
    """Seed of the initial weights and of the data order."""
    robot_node: bool = False
    """Add a robot node to every graph (off in the paper)."""
    normalise_target: bool = True
    """Train on V_AP / (training mean of V_AP) instead of raw cost units."""
    threads: int = 1
    """torch intra-op threads while training (1: tiny batches gain nothing from more); the
    native engine runs on one thread."""
    cache_dir: str | None = None
    """Where graph caches go (default: ``<data>/cache``)."""
    decision_envs: int = 16
    """Decision-level quality (:mod:`antplan.learning.decisions`) on the first K validation
    environments (0: not measured). It costs exact V_AP at every candidate, so it is capped."""
    decision_sequences: int = 5
    """Myopic task sequences per environment for the decision-level quality."""
    decision_length: int = 10
    """Tasks per sequence for the decision-level quality."""
    decision_candidates: str = "alg1"
    """Candidate generator of the decision-level quality (the A.P. policies' own, e.g. the
    restaurant's ``followup:1``)."""
    decision_weight: float = 1.0
    """w of the decision-level quality's totals, cost + w V (the A.P. policies' weight)."""
    arch: str = "sage"
    """Graph layers: ``sage`` (the paper's SAGEConv) or ``transformer`` (the follow-up's
    TransformerConv + BatchNorm)."""
    pool: str = "mean"
    """Readout: ``mean`` (the paper) or ``mean+add`` (the follow-up)."""
    widths: tuple[int, ...] | None = None
    """Per-layer widths (the follow-up: 256, 128, 32, 8; overrides ``hidden``); None =
    ``hidden`` x 3."""
    edge_features: bool = False
    """Feed the domain's edge features to the layers (transformer only)."""
    engine: str = "native"
    """How the steps are computed (engine.py): ``native`` (C++, the SAGE model) or ``pyg`` (the
    PyG model with autograd, the reference). Other architectures than ``sage`` always train on
    PyG: for them the field reads ``pyg``."""

    def __post_init__(self) -> None:
        self._check_arch()
        if self.engine not in ENGINES:
            raise AntplanError(
                f"train config: engine must be one of {ENGINES}, got {self.engine!r}"
            )
        if self.arch != "sage":
            self.engine = "pyg"
        if self.decision_envs < 0:
            raise AntplanError(
                f"train config: decision_envs must be at least 0, got {self.decision_envs}"
            )
        for name in (
            "epochs",
            "batch_size",
            "hidden",
            "threads",
            "decision_sequences",
            "decision_length",
        ):
            if getattr(self, name) < 1:
                raise AntplanError(
                    f"train config: {name} must be at least 1, got {getattr(self, name)}"
                )
        if not (math.isfinite(self.lr) and self.lr > 0):
            raise AntplanError(f"train config: lr must be a positive number, got {self.lr}")
        if not (math.isfinite(self.decision_weight) and self.decision_weight >= 0):
            raise AntplanError(
                f"train config: decision_weight must be a number >= 0, got {self.decision_weight}"
            )

    def _check_arch(self) -> None:
        if self.arch not in ARCHS:
            raise AntplanError(f"train config: arch must be one of {ARCHS}, got {self.arch!r}")
        if self.pool not in POOLS:
            raise AntplanError(f"train config: pool must be one of {POOLS}, got {self.pool!r}")
        if self.widths is not None:
            self.widths = tuple(self.widths)
            if not self.widths or any(isinstance(w, bool) or w < 1 for w in self.widths):
                raise AntplanError(
                    f"train config: widths must be integers >= 1, got {list(self.widths)}"
                )
        if self.edge_features and self.arch != "transformer":
            raise AntplanError(
                "train config: edge_features needs arch 'transformer' (SAGEConv reads none)"
            )

    def to_json(self) -> dict:
        """The config as JSON; the fields added later (``TRAIN_DEFAULTS``) only where they differ
        from what older runs had (so a PyG run of the paper's model writes the old fields)."""
        out = asdict(self)
        for key, default in TRAIN_DEFAULTS.items():
            if out[key] == default:
                del out[key]
            elif isinstance(out[key], tuple):
                out[key] = list(out[key])
        return out

    def model_config(self, in_features: int, edge_dim: int = 0) -> ModelConfig:
        """The model these options describe, for node features of width ``in_features``."""
        widths = self.widths or ()
        return ModelConfig(
            in_features=in_features,
            hidden=widths[-1] if widths else self.hidden,
            layers=len(widths) if widths else 3,
            arch=self.arch,
            pool=self.pool,
            widths=widths,
            edge_dim=edge_dim,
        )

    def sidecar(self, suffix: str) -> Path:
        """``model.pt`` -> ``model<suffix>`` beside it."""
        out = Path(self.output)
        return out.with_name(out.stem + suffix)


Log = Callable[[str], None]

_logger = logging.getLogger(__name__)


def train(config: TrainConfig, log: Log | None = None, progress: Progress | None = None) -> dict:
    """Run the training of ``config``; return the quality report (also written as JSON).

    Messages go to ``log`` (default: the ``antplan.learning.train`` logger at INFO); the steps
    of each epoch go through ``progress`` when given (the CLI draws a bar with it).
    """
    log = log or _logger.info
    threads_before = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        t0 = time.perf_counter()
        train_set, val_set = _load_data(config, log)
        train_mean = mean_of(train_set.y)
        scale = train_mean if config.normalise_target and train_mean > 0 else 1.0
        torch.manual_seed(config.seed)
        gen = torch.Generator().manual_seed(config.seed)
        edge_dim = train_set.edge_attr.shape[1] if train_set.edge_attr is not None else 0
        model = AntModel(config.model_config(train_set.x.shape[1], edge_dim))
        engine = engine_for(config.engine, model, config.lr)
        y_scaled = (train_set.y / scale).float()
        base_train = float((train_set.y - train_mean).abs().mean())
        log(f"mean predictor ({train_mean:.1f}): train MAE {base_train:.2f}")
        rows, best = [], _Best()
        for epoch in range(1, config.epochs + 1):
            te = time.perf_counter()
            order = torch.randperm(len(train_set), generator=gen)
            label = f"epoch {epoch}/{config.epochs}"
            abs_sum = engine.epoch(train_set, order, y_scaled, config.batch_size, label, progress)
            row = {
                "epoch": epoch,
                "train_mae": abs_sum / len(train_set) * scale,  # as trained, over the epoch
                "val_mae": None,
                "seconds": time.perf_counter() - te,  # the training pass, without validation
            }
            msg = f"epoch {epoch}: train MAE {row['train_mae']:.2f}"
            if val_set is not None:
                val_pred = engine.predict(val_set, scale)
                row["val_mae"] = float(np.abs(val_pred - val_set.y.numpy()).mean())
                msg += f", val MAE {row['val_mae']:.2f}"
                best.offer(epoch, row["val_mae"], engine.state_dict)
            log(msg + f" ({row['seconds']:.1f} s)")
            rows.append(row)
        best_epoch = best.restore(model)
        if best_epoch is None:  # no validation: the last epoch's weights
            model.load_state_dict(engine.state_dict())
            best_epoch = config.epochs
        if val_set is not None:
            log(f"kept the weights of epoch {best_epoch} (lowest validation MAE)")
        seconds = time.perf_counter() - t0
        _check_finite(model)
        report = _write_outputs(
            config, model, train_set, val_set, scale, rows, seconds, best_epoch, log
        )
        log("quality: " + json.dumps(report, sort_keys=False))
        return report
    finally:
        torch.set_num_threads(threads_before)


def mean_of(values: torch.Tensor) -> float:
    """The exactly rounded mean of ``values`` (math.fsum: the same bits on every machine, where
    a vectorised sum's order depends on the CPU's vector width)."""
    return math.fsum(values.tolist()) / len(values) if len(values) else math.nan


class _Best:
    """The weights of the epoch with the lowest finite validation MAE (earliest on ties)."""

    def __init__(self) -> None:
        self.epoch: int | None = None
        self.mae = math.inf
        self.weights: dict[str, torch.Tensor] = {}

    def offer(self, epoch: int, mae: float, weights: Callable[[], dict[str, torch.Tensor]]) -> None:
        """Keep ``weights()`` (a copy of the current weights) if ``mae`` is the best so far."""
        if math.isfinite(mae) and mae < self.mae:
            self.epoch, self.mae = epoch, mae
            self.weights = weights()

    def restore(self, model: AntModel) -> int | None:
        """Load the kept weights into ``model``; their epoch (None if none was offered)."""
        if self.epoch is not None:
            model.load_state_dict(self.weights)
        return self.epoch


def _load_data(config: TrainConfig, log: Log) -> tuple[GraphSet, GraphSet | None]:
    """The training graphs and the validation graphs (None without ``config.val``), one domain."""
    sets = []
    for name, folder in (("train", config.train), ("val", config.val)):
        if folder is None:
            sets.append(None)
            continue
        t = time.perf_counter()
        graphs, built = load_graphs(
            folder, config.robot_node, config.cache_dir, edge_features=config.edge_features
        )
        log(
            f"{name}: {len(graphs)} graphs from {folder} "
            f"({'built' if built else 'cached'}, {time.perf_counter() - t:.1f} s)"
        )
        sets.append(graphs)
    train_set, val_set = sets
    if val_set is not None and val_set.domain != train_set.domain:
        raise AntplanError(
            f"{config.val}: a {val_set.domain} data set; the training set {config.train} is "
            f"{train_set.domain}"
        )
    if config.decision_envs and config.val is not None:
        known = get_domain(train_set.domain).candidate_generators
        spec = parse_generator(config.decision_candidates, known)
        config.decision_candidates = str(spec)
    return train_set, val_set


def _check_finite(model: AntModel) -> None:
    """Refuse to save a model with a NaN or infinite weight (it would rank nothing)."""
    for name, w in model.named_parameters():
        if not bool(torch.isfinite(w).all()):
            raise AntplanError(
                f"training diverged: weights '{name}' are not finite; nothing was written "
                "(try a smaller learning rate)"
            )


def _write_outputs(
    config: TrainConfig,
    model: AntModel,
    train_set: GraphSet,
    val_set: GraphSet | None,
    scale: float,
    rows: list[dict],
    seconds: float,
    best_epoch: int,
    log: Log,
) -> dict:
    """Write the checkpoint and its sidecars (config, curve, quality); return the report."""
    train_json = config.to_json()
    save_checkpoint(
        config.output,
        model,
        domain=train_set.domain,
        target_scale=scale,
        robot=config.robot_node,
        train={**train_json, "best_epoch": best_epoch},
        data=config.train,
    )
    write_json_atomic(config.sidecar(".config.json"), train_json)
    _write_curve(config, rows)
    train_mean = mean_of(train_set.y)
    report = {
        "train_seconds": seconds,
        "train_states": len(train_set),
        "train_mean_v_ap": train_mean,
        "epochs": config.epochs,
        "best_epoch": best_epoch,
        "epoch_selection": "lowest validation MAE" if val_set is not None else "last epoch",
    }
    if val_set is not None:
        val_pred = predict(model, val_set, scale)
        report["val"] = quality_report(
            val_pred, val_set.y.numpy(), val_set.env_seed.numpy(), train_mean
        )
        if config.decision_envs > 0:
            report["decisions"] = _decisions(config, model, scale, train_set.domain, log)
            report["decisions"]["spearman_within_env"] = report["val"]["model"][
                "spearman_within_env"
            ]
    write_json_atomic(config.sidecar(".quality.json"), report)
    return report


def _decisions(config: TrainConfig, model: AntModel, scale: float, domain: str, log: Log) -> dict:
    """Decision-level quality of the kept weights on the first validation environments."""
    from antplan.anticipation.labels import dataset_checksums, read_shard_env_json, verify_shard
    from antplan.domains import env_from_json
    from antplan.learning.decisions import decision_quality
    from antplan.learning.estimator import Estimator

    t = time.perf_counter()
    envs = []
    for path, sha in dataset_checksums(config.val)[: config.decision_envs]:
        verify_shard(path, sha)
        envs.append(env_from_json(read_shard_env_json(path)))
    est = Estimator(model, scale, config.robot_node, threads=None, domain=domain)
    out = decision_quality(
        est, envs, config.decision_sequences, config.decision_length,
        generator=config.decision_candidates, weight=config.decision_weight,
    )  # fmt: skip
    log(
        f"decisions: {out['multi_candidate_decisions']} with |G_tau| > 1 on {len(envs)} "
        f"validation envs ({time.perf_counter() - t:.1f} s)"
    )
    return out


def _write_curve(config: TrainConfig, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(
        buf, fieldnames=["epoch", "train_mae", "val_mae", "seconds"], lineterminator="\n"
    )
    w.writeheader()
    for r in rows:
        w.writerow(
            {
                k: ("" if v is None else (f"{v:.6g}" if isinstance(v, float) else v))
                for k, v in r.items()
            }
        )
    write_text_atomic(config.sidecar(".curve.csv"), buf.getvalue())

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=100)
    epochs = [r["epoch"] for r in rows]
    ax.plot(epochs, [r["train_mae"] for r in rows], "o-", label="train")
    if any(r["val_mae"] is not None for r in rows):
        ax.plot(epochs, [r["val_mae"] for r in rows], "s-", label="validation")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MAE of V_AP (cost units)")
    ax.set_title("learning curve")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(config.sidecar(".curve.png")) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})
    plt.close(fig)
