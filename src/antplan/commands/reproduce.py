"""``antplan reproduce``: data, training, evaluation and report in one resumable command."""

from __future__ import annotations

import argparse

from antplan.commands._flags import add_domain_option
from antplan.commands._parallel import add_parallel_options

DESCRIPTION = """\
Run the paper's whole pipeline at a named scale into OUT: labelled data (datagen), the
estimator (train), the evaluation (evaluate) and the report (report). Each stage skips what is
already done, so an interrupted run is resumed by running the same command again.

Scales (sizes in docs/results.md):
  smoke  6+2 environments x 30 states, 2 epochs; 2 x 3 sequences x 4 tasks  (<= 60 s)
  small  40+10 environments x 100 states, 5 epochs; 8 x 20 x 10             (<= 5 min)
  paper  250+150 environments x 200 states, 10 epochs; 32 x 100 x 10        (the paper's sizes)"""

EPILOG = """\
examples:
  antplan reproduce --scale smoke -o runs/smoke
  antplan reproduce --scale small -o runs/small --workers 2
  antplan reproduce --scale paper -o runs/paper"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "reproduce",
        help="the whole pipeline at a named scale",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--scale",
        choices=("smoke", "small", "paper"),
        default="paper",
        help="sizes of the run (default: paper, the paper's sizes, about 15 min on 2 cores)",
    )
    p.add_argument(
        "-o", "--output", default=None, metavar="OUT", help="run folder (default: runs/SCALE)"
    )
    add_parallel_options(p, "the datagen and evaluation shards")
    p.add_argument("--seed", type=int, default=0, help="training and evaluation seed")
    add_domain_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from antplan.commands._flags import cli_errors, domain_arg
    from antplan.commands._parallel import ShardBars
    from antplan.experiments.execution import check_workers
    from antplan.experiments.reproduce import SCALES, reproduce

    domain = domain_arg(args.domain)
    output = args.output or f"runs/{args.scale}"
    bars = ShardBars()
    with cli_errors():
        check_workers(args.workers)
        try:
            reproduce(
                SCALES[args.scale],
                output,
                workers=args.workers,
                scheduler=args.scheduler,
                seed=args.seed,
                domain=domain.name,
                progress=bars,
            )
        finally:
            bars.close()
    print((Path(output) / "report" / "table.md").read_text(), end="")
    return 0
