"""``antplan train``: fit the anticipatory-cost GNN to a labelled data set (paper section V-C)."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
Train the graph neural network that estimates the anticipatory cost V_AP(s) of a state (three
SAGEConv layers with LeakyReLU, mean pooling, a linear head) on the data set made by
'antplan datagen'. Defaults are the paper's: mean absolute error, Adam with learning rate 0.01,
batch size 8, 10 epochs. Graphs are built once and cached under DATA/cache/. The SAGE model's
steps run in native code (--engine pyg: through PyG and autograd, the reference).

Writes MODEL (the checkpoint) and beside it MODEL-stem.config.json (the training
configuration), .curve.csv and .curve.png (train and validation MAE per epoch) and
.quality.json: on the --val data, MAE, MAE / mean V_AP and the within-environment Spearman rank
correlation of estimate and true V_AP, each beside the baseline that predicts the training mean.

--arch transformer --pool mean+add --widths 256,128,32,8 --edge-features is the restaurant
follow-up's estimator (TransformerConv layers with BatchNorm, edge features where the domain has
them, mean and sum pooling); the defaults are the paper's (docs/learning.md compares them)."""

EPILOG = """\
examples:
  antplan train data/train --val data/test -o model.pt
  antplan train data/train --val data/test -o runs/h64/model.pt --hidden 64 --seed 1
  antplan train data/train -o model.pt --epochs 2 --robot-node
  antplan train data/rtrain --val data/rtest -o tf.pt --arch transformer --edge-features
  antplan train data/rtrain -o tf.pt --arch transformer --pool mean+add --widths 256,128,32,8
  antplan train data/rtrain --val data/rtest -o runs/sage-ma/model.pt --pool mean+add
  antplan train data/train --val data/test -o ref.pt --engine pyg"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "train",
        help="train the anticipatory-cost estimator (GNN)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("data", metavar="DATA", help="training data set folder")
    p.add_argument(
        "--val",
        metavar="DATA",
        default=None,
        help="validation data set folder (held-out test environments)",
    )
    p.add_argument("-o", "--output", required=True, metavar="MODEL.pt", help="checkpoint path")
    p.add_argument("--epochs", type=int, default=10, help="epochs (default: 10)")
    p.add_argument("--batch-size", type=int, default=8, help="graphs per step (default: 8)")
    p.add_argument("--lr", type=float, default=0.01, help="Adam learning rate (default: 0.01)")
    p.add_argument("--hidden", type=int, default=32, help="layer width (default: 32)")
    _add_arch_arguments(p)
    p.add_argument(
        "--seed", type=int, default=0, help="seed of weights and data order (default: 0)"
    )
    p.add_argument("--robot-node", action="store_true", help="add a robot node to each graph")
    p.add_argument(
        "--raw-target",
        action="store_true",
        help="train on raw cost units instead of V_AP / training mean",
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    p.add_argument(
        "--engine",
        choices=("native", "pyg"),
        default="native",
        help="how the training steps are computed: native (C++, the SAGE model; other "
        "architectures train on PyG) or pyg (the PyG model with autograd, the reference) "
        "(default: native)",
    )
    p.add_argument(
        "--decision-envs",
        type=int,
        default=16,
        metavar="K",
        help="decision-level quality on the first K --val environments (0: skip; it plans "
        "exactly at every candidate) (default: 16)",
    )
    p.add_argument(
        "--decision-candidates",
        default="alg1",
        metavar="GEN",
        help="candidate generator of the decision-level quality, the A.P. policies' own (e.g. "
        "the restaurant's followup:1) (default: alg1)",
    )
    p.add_argument(
        "--decision-weight",
        type=float,
        default=1.0,
        metavar="W",
        help="the decision-level quality ranks candidates by plan cost + W x V, the A.P. "
        "policies' --ap-weight (default: 1)",
    )
    p.add_argument(
        "--cache-dir", default=None, metavar="DIR", help="graph cache folder (default: DATA/cache)"
    )
    p.set_defaults(func=run)


def _add_arch_arguments(p: argparse.ArgumentParser) -> None:
    """The estimator architecture options (docs/learning.md, "Architectures")."""
    p.add_argument(
        "--arch",
        choices=("sage", "transformer"),
        default="sage",
        help="graph layers: sage (the paper's SAGEConv) or transformer (TransformerConv + "
        "BatchNorm, the restaurant follow-up's) (default: sage)",
    )
    p.add_argument(
        "--pool",
        choices=("mean", "mean+add"),
        default="mean",
        help="graph readout: mean, or mean and sum side by side (default: mean)",
    )
    p.add_argument(
        "--widths",
        default=None,
        metavar="W1,W2,...",
        help="per-layer widths, e.g. 256,128,32,8 (default: --hidden x 3)",
    )
    p.add_argument(
        "--edge-features",
        action="store_true",
        help="give the layers the domain's edge features (--arch transformer; e.g. the "
        "restaurant's distances and edge kinds)",
    )


def run(args: argparse.Namespace) -> int:
    import sys

    from antplan.learning.train import TrainConfig, train

    _check_args(args)
    config = TrainConfig(
        train=args.data,
        output=args.output,
        val=args.val,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        hidden=args.hidden,
        seed=args.seed,
        robot_node=args.robot_node,
        normalise_target=not args.raw_target,
        threads=args.threads,
        cache_dir=args.cache_dir,
        arch=args.arch,
        pool=args.pool,
        widths=_widths(args.widths),
        edge_features=args.edge_features,
        decision_envs=args.decision_envs,
        decision_candidates=args.decision_candidates,
        decision_weight=args.decision_weight,
        engine=args.engine,
    )
    from tqdm import tqdm

    from antplan.commands._flags import bar_columns

    train(
        config,
        log=lambda msg: print(f"antplan train: {msg}", file=sys.stderr, flush=True),
        progress=lambda steps, desc: tqdm(
            steps, desc=desc, disable=None, leave=False, mininterval=1.0, ncols=bar_columns()
        ),
    )
    print(config.output)
    return 0


SIDECARS = (".config.json", ".curve.csv", ".curve.png", ".quality.json")
"""The files ``train`` writes beside the checkpoint (``model.pt`` -> ``model.config.json``)."""


def _check_args(args: argparse.Namespace) -> None:
    """Every numeric option in range and every output writable, before any data is read."""
    from pathlib import Path

    from antplan.commands._flags import bounded
    from antplan.core.errors import AntplanError
    from antplan.core.io import MAX_SEED, check_output_file, check_output_folder

    bounded(args.epochs, "--epochs", 1, 100_000)
    bounded(args.batch_size, "--batch-size", 1, 1 << 16)
    bounded(args.lr, "--lr", 0.0, 1e3)
    bounded(args.hidden, "--hidden", 1, 4096)
    bounded(args.seed, "--seed", 0, MAX_SEED)
    bounded(args.threads, "--threads", 1, 1024)
    bounded(args.decision_envs, "--decision-envs", 0, 100_000)
    bounded(args.decision_weight, "--decision-weight", 0.0, 1e6)
    _widths(args.widths)
    if args.edge_features and args.arch != "transformer":
        raise AntplanError(
            "--edge-features: needs --arch transformer (SAGEConv reads no edge features)"
        )
    out = Path(args.output)
    for path in (out, *(out.with_name(out.stem + s) for s in SIDECARS)):
        check_output_file(path)
    if args.cache_dir is not None:
        check_output_folder(args.cache_dir)


def _widths(text: str | None) -> tuple[int, ...] | None:
    """``--widths 256,128,32,8`` -> ``(256, 128, 32, 8)`` (1 to 64 widths in [1, 4096])."""
    from antplan.core.errors import AntplanError

    if text is None:
        return None
    try:
        widths = tuple(int(w) for w in text.split(","))
    except ValueError:
        widths = ()
    if not 1 <= len(widths) <= 64 or not all(1 <= w <= 4096 for w in widths):
        raise AntplanError(
            f"--widths: expected 1 to 64 comma-separated integers in [1, 4096], got {text!r}"
        )
    return widths
