"""``antplan datagen``: label random states of a range of environments with V_AP (paper V-B)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from antplan.commands._parallel import add_parallel_options, check_workers, env_progress_bar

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
  antplan datagen --envs 0:4 --states 10 -o /tmp/small --planner fd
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
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="data set folder")
    add_parallel_options(p, "the shards")
    p.add_argument(
        "--planner",
        choices=("native", "fd", "python"),
        default=None,
        help="optimal planner (default: native when built, else python)",
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="CONFIG.json",
        help="world generator configuration (default: the built-in defaults)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace shards made by another configuration or version",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:

    from antplan.core.errors import AntplanError
    from antplan.core.io import load_with
    from antplan.domains.blockworld.config import WorldConfig
    from antplan.experiments import datagen as dg
    from antplan.experiments.execution import default_workers, run_shards

    seeds = dg.parse_range(args.envs)
    if args.states < 1:
        raise AntplanError(f"--states {args.states}: expected a positive number")
    check_workers(args.workers)
    world = load_with(args.config, WorldConfig.from_json) if args.config else WorldConfig()
    planner = dg.resolve_planner(args.planner)
    cfg = dg.DatagenConfig(seeds=seeds, states=args.states, planner=planner, world=world)
    for warning in dg.split_warnings(seeds, args.output):
        print(f"antplan datagen: {warning}", file=sys.stderr)
    folder = Path(args.output)
    dg.prepare_folder(folder)
    todo = dg.pending_seeds(folder, cfg, force=args.force)

    n_workers = min(args.workers or default_workers(), max(len(todo), 1))
    where = f"scheduler {args.scheduler}" if args.scheduler else f"{n_workers} local workers"
    print(
        f"antplan datagen: {len(seeds)} environments x {args.states} states, planner {planner}; "
        f"{len(seeds) - len(todo)} shards already done, "
        + (f"{len(todo)} to make on {where}" if todo else "nothing to make"),
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    totals = {"plans": 0, "generate_s": 0.0, "plan_s": 0.0, "write_s": 0.0}
    bar = env_progress_bar(len(todo), "datagen")

    def progress(result: dict) -> None:
        for key in totals:
            totals[key] += result[key]
        elapsed = max(time.perf_counter() - t0, 1e-9)
        bar.set_postfix_str(
            f"{totals['plans']:,} plans, {totals['plans'] / elapsed:,.0f} plans/s", refresh=False
        )
        bar.update(1)

    try:
        for _ in run_shards(
            dg.label_shard,
            dg.jobs(folder, cfg, todo),
            workers=args.workers,
            scheduler=args.scheduler,
            progress=progress,
        ):
            pass
    finally:
        bar.close()
    data = dg.write_manifest(folder, cfg, dg.intended_split(seeds, folder))
    wall = time.perf_counter() - t0
    rate = totals["plans"] / wall if wall > 0 else 0.0
    print(
        f"antplan datagen: {len(todo)} environments, {totals['plans']:,} plans in {wall:.1f} s "
        f"({rate:,.0f} plans/s; worker time: generate {totals['generate_s']:.1f} s, "
        f"plan {totals['plan_s']:.1f} s, write {totals['write_s']:.1f} s); data set of "
        f"{data['environments']} environments, {data['plans']:,} labels in {folder}",
    )
    return 0
