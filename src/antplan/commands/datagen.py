"""``antplan datagen``: label random states of a range of environments with V_AP (paper V-B)."""

from __future__ import annotations

import argparse

from antplan.commands._flags import add_backend_option, add_config_option, add_domain_option
from antplan.commands._parallel import add_parallel_options

DESCRIPTION = """\
Generate the labelled data the estimator learns from (paper section V-B). For every environment
seed in --envs: the environment, --states random states (blocks placed at random, one per
location; the robot at a random block's location), the optimal cost of each of its tasks from
each state and their probability-weighted mean V_AP (Eq. 3). One Parquet shard per environment
under OUT/shards/, and OUT/manifest.json once all shards exist.

Seed ranges: training 0-9999, test 10000-19999, evaluation 20000+ (see docs/data.md).
A re-run skips finished shards, so an interrupted run is resumed by running it again; the result
is byte-identical to an uninterrupted run."""

EPILOG = """\
examples:
  antplan datagen --envs 0:250 --states 200 -o data/train
  antplan datagen --envs 10000:10150 --states 200 -o data/test --workers 2
  antplan datagen --envs 0:4 --states 10 -o /tmp/small --backend fd
  antplan datagen --envs 0:250 -o data/train --scheduler tcp://scheduler-host:8786"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "datagen",
        help="label random states with their anticipatory cost (training/test data)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--envs",
        required=True,
        metavar="START:STOP",
        help="environment seeds, STOP exclusive (e.g. 0:250)",
    )
    p.add_argument(
        "--states",
        type=int,
        default=200,
        metavar="N",
        help="random states per environment (default: 200)",
    )
    p.add_argument(
        "--state-source",
        choices=("random", "sequences", "mixed"),
        default="random",
        help="states to label: random placements (the paper), the states task sequences of "
        "myopic and exact A.P. meet with their alternate goal states, or half of each "
        "(default: random; see docs/data.md)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="data set folder")
    add_parallel_options(p, "the shards")
    add_backend_option(p, "native when built, else python")
    add_domain_option(p)
    add_config_option(p)
    p.add_argument(
        "--horizon",
        type=int,
        default=1,
        metavar="H",
        help="label the expected myopic cost of the next H tasks (default: 1, V_AP)",
    )
    p.add_argument(
        "--horizon-samples",
        type=int,
        default=64,
        metavar="M",
        help="Monte Carlo task sequences per state for H > 1 (default: 64)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace shards made by another configuration or version",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from antplan.commands import _flags as flags
    from antplan.commands._flags import cli_errors, domain_arg, world_config
    from antplan.commands._parallel import ShardBars
    from antplan.core.io import check_output_folder
    from antplan.experiments import datagen as dg

    domain = domain_arg(args.domain)
    seeds = flags.seeds_arg(args.envs)
    flags.bounded(args.states, "--states", 1, flags.MAX_STATES, flags.MEMORY)
    flags.bounded(args.horizon, "--horizon", 1, 10)
    flags.bounded(args.horizon_samples, "--horizon-samples", 1, 100_000)
    flags.check_workers_arg(args.workers)
    check_output_folder(args.output)
    bars = ShardBars()
    with cli_errors():
        world = world_config(args, domain)
        backend = dg.resolve_backend(args.backend, domain.name)
        cfg = dg.DatagenConfig(
            seeds,
            args.states,
            backend,
            world,
            domain.name,
            state_source=args.state_source,
            horizon=args.horizon,
            horizon_samples=args.horizon_samples,
        )
        flags.check_scheduler(args.scheduler)
        try:
            summary = dg.run_datagen(
                cfg,
                args.output,
                args.workers,
                args.scheduler,
                force=args.force,
                progress=bars,
                scheduler_timeout=args.scheduler_timeout,
            )
        finally:
            bars.close()
    print(f"antplan datagen: {summary}")
    return 0
