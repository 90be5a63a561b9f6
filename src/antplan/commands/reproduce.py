"""``antplan reproduce``: data, training, evaluation and report in one resumable command."""

from __future__ import annotations

import argparse
from pathlib import Path

from antplan.commands._flags import (
    add_ap_options,
    add_candidates_option,
    add_config_option,
    add_domain_option,
)
from antplan.commands._parallel import add_parallel_options

DESCRIPTION = """\
Run the paper's whole pipeline at a named scale into OUT: labelled data (datagen), the
estimator (train), the evaluation (evaluate) and the report (report). Each stage skips what is
already done, so an interrupted run is resumed by running the same command again.

Scales (sizes in docs/results.md):
  smoke  6+2 environments x 30 states, 2 epochs; 2 x 3 sequences x 4 tasks  (<= 60 s)
  small  40+10 environments x 100 states, 5 epochs; 8 x 20 x 10             (<= 5 min)
  paper  250+150 environments x 200 states, 10 epochs; 32 x 100 x 10        (the paper's sizes)

Other domains size their scales themselves (restaurant, the follow-up's: 20+4 maps x 500
states; 16 maps x 50 sequences x 40 tasks, the family mix, simulated annealing, the
follow-up's candidates; sizes in docs/results-restaurant.md)."""

EPILOG = """\
examples:
  antplan reproduce --scale smoke -o runs/smoke
  antplan reproduce --scale small -o runs/small --workers 2
  antplan reproduce --scale paper -o runs/paper
  antplan reproduce --scale small --config world.json -o runs/small-world
  antplan reproduce --scale small --candidates wide:1 -o runs/small-wide
  antplan reproduce --domain restaurant --scale smoke -o runs/restaurant-smoke
  antplan reproduce --domain restaurant --scale paper -o runs/restaurant-paper
  antplan reproduce --domain restaurant --scale small --candidates alg1 -o runs/r-small-alg1"""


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
        help="sizes of the run (default: paper, the paper's sizes; budget 30 min on 2 cores)",
    )
    p.add_argument(
        "-o", "--output", default=None, metavar="OUT", help="run folder (default: runs/SCALE)"
    )
    add_parallel_options(p, "the datagen and evaluation shards")
    p.add_argument("--seed", type=int, default=0, help="training and evaluation seed")
    p.add_argument(
        "--state-source",
        choices=("random", "sequences", "mixed"),
        default="random",
        help="states the data sets label (datagen --state-source; default: random)",
    )
    add_candidates_option(p, default=None, default_help=_scale_candidates())
    add_ap_options(p, weight=None, accept=None)
    add_domain_option(p)
    add_config_option(p)
    p.set_defaults(func=run)


def _scale_candidates() -> str:
    """The scales' generators, per domain (``Domain.reproduce_scales``; alg1 where not set)."""
    from antplan.domains import domain_names, get_domain

    parts = []
    for name in domain_names():
        scales = getattr(get_domain(name), "reproduce_scales", None) or {}
        gens = sorted({str(own.get("candidates", "alg1")) for own in scales.values()} or {"alg1"})
        parts.append(f"{name} {'/'.join(gens)}")
    return f"the scale's ({', '.join(parts)})"


FILES = ("scale.json", "timings.json", "model.pt", "model.config.json", "model.curve.csv",
         "model.curve.png", "model.quality.json")  # fmt: skip
FOLDERS = ("data", "data/train", "data/test", "results", "report")
"""What ``reproduce`` writes inside OUT: each is checked before the first stage starts."""


def _check_outputs(out: Path) -> None:
    """OUT a writable folder (or creatable) and everything inside of the right kind."""
    from antplan.core.io import check_output_file, check_output_folder

    check_output_folder(out)
    for name in FOLDERS:
        check_output_folder(out / name)
    for name in FILES:
        check_output_file(out / name)


def run(args: argparse.Namespace) -> int:
    from antplan.anticipation.planners import candidate_generator
    from antplan.commands._flags import (
        bounded,
        check_scheduler,
        check_workers_arg,
        cli_errors,
        domain_arg,
        world_config,
    )
    from antplan.commands._parallel import ShardBars
    from antplan.core.candidates import GeneratorError
    from antplan.core.errors import AntplanError
    from antplan.core.io import MAX_SEED
    from antplan.experiments.reproduce import reproduce, scale_for

    domain = domain_arg(args.domain)
    try:
        given = args.candidates
        candidates = None if given is None else candidate_generator(domain.name, given)
    except GeneratorError as exc:
        raise AntplanError(f"--candidates {exc.text}: {exc.problem}") from None
    world = world_config(args, domain)  # the data sets, the model and the evaluation
    output = args.output or f"runs/{args.scale}"
    bounded(args.seed, "--seed", 0, MAX_SEED)
    check_workers_arg(args.workers)
    _check_outputs(Path(output))
    bars = ShardBars()
    with cli_errors():
        check_scheduler(args.scheduler)
        try:
            reproduce(
                scale_for(args.scale, domain.name),
                output,
                workers=args.workers,
                scheduler=args.scheduler,
                seed=args.seed,
                domain=domain.name,
                progress=bars,
                scheduler_timeout=args.scheduler_timeout,
                state_source=args.state_source,
                world=world,
                candidates=candidates,
                ap_weight=args.ap_weight,
                accept=args.accept,
            )
        finally:
            bars.close()
    print((Path(output) / "report" / "table.md").read_text(), end="")
    return 0
