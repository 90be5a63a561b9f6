"""``antplan evaluate``: solve paired task sequences with each planner (paper section VII)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from antplan.commands._parallel import add_parallel_options, check_workers, env_progress_bar

DESCRIPTION = """\
Evaluate planners on task sequences (paper section VII, Table I). For every environment seed in
--envs, --sequences sequences of --length tasks drawn from the environment's task distribution;
every planner sees the same environments, start states (random placement, robot at the start)
and task sequences. Planners: myopic (optimal plan per task), ap (Alg. 1 with the learned
estimate), prep-myopic and prep-ap (after task-free preparation), oracle-ap and oracle-prep
(the exact V_AP in place of the estimate; --oracle-envs K runs them on the first K environments).

One row per executed task in OUT/shards/env-<seed>.parquet; OUT/config.json records the
configuration. A re-run skips finished environments; a folder made with another configuration
is refused (or restarted with --force). Summarise with 'antplan report OUT'."""

EPILOG = """\
examples:
  antplan evaluate --model model.pt --envs 20000:20032 --sequences 100 --length 10 -o results
  antplan evaluate --model model.pt --envs 20000:20004 --sequences 10 \\
      --planners myopic,ap,oracle-ap -o /tmp/results --workers 2
  antplan evaluate --envs 20000:20002 --planners myopic,oracle-ap --sequences 5 -o /tmp/oracle"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "evaluate",
        help="run planners on paired task sequences",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--model",
        default=None,
        metavar="MODEL.pt",
        help="estimator checkpoint (antplan train); needed by ap and the prep planners",
    )
    p.add_argument(
        "--envs",
        default="20000:20032",
        metavar="START:STOP",
        help="environment seeds, STOP exclusive (default: 20000:20032)",
    )
    p.add_argument(
        "--sequences",
        type=int,
        default=100,
        metavar="N",
        help="task sequences per environment (default: 100)",
    )
    p.add_argument(
        "--length", type=int, default=10, metavar="N", help="tasks per sequence (default: 10)"
    )
    p.add_argument(
        "--planners",
        default="myopic,ap,prep-myopic,prep-ap,oracle-ap",
        metavar="LIST",
        help="comma-separated planners (default: %(default)s)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="results folder")
    p.add_argument("--seed", type=int, default=0, help="experiment seed (default: 0)")
    p.add_argument(
        "--oracle-envs",
        type=int,
        default=None,
        metavar="K",
        help="run the oracle planners on the first K environments only",
    )
    p.add_argument(
        "--prep-iterations",
        type=int,
        default=200,
        metavar="N",
        help="preparation hill-climbing rounds (default: 200)",
    )
    p.add_argument(
        "--planner",
        dest="backend",
        default=None,
        choices=("native", "python", "fd"),
        help="optimal planner backend (default: native when built, else python)",
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="CONFIG.json",
        help="world generator configuration (default: the built-in defaults)",
    )
    add_parallel_options(p, "the environments")
    p.add_argument(
        "--force", action="store_true", help="replace results made by another configuration"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from antplan.core.io import load_with
    from antplan.domains.blockworld.config import WorldConfig
    from antplan.experiments.datagen import parse_range, resolve_planner
    from antplan.experiments.evaluate import ExperimentConfig, file_sha256

    seeds = parse_range(args.envs)
    names = tuple(p.strip() for p in args.planners.split(",") if p.strip())
    cfg = ExperimentConfig(
        envs=(seeds.start, seeds.stop),
        sequences=args.sequences,
        length=args.length,
        planners=names,
        model=str(Path(args.model).resolve()) if args.model else None,
        model_sha256=file_sha256(args.model) if args.model else None,
        seed=args.seed,
        oracle_envs=args.oracle_envs,
        prep_iterations=args.prep_iterations,
        backend=resolve_planner(args.backend),
        world=(
            load_with(args.config, WorldConfig.from_json) if args.config else WorldConfig()
        ).to_json(),
    )
    run_experiment(
        cfg, Path(args.output), workers=args.workers, scheduler=args.scheduler, force=args.force
    )
    return 0


def run_experiment(cfg, folder: Path, workers=None, scheduler=None, force=False) -> dict:
    """Evaluate ``cfg`` into ``folder`` (resumable); print a summary line; return the totals."""

    from antplan.experiments import evaluate as ev
    from antplan.experiments.execution import default_workers, run_shards

    check_workers(workers)
    todo = ev.prepare_folder(folder, cfg, force=force)
    n_workers = 1 if scheduler else min(workers or default_workers(), max(len(todo), 1))
    print(
        f"antplan evaluate: {len(cfg.seeds)} environments x {cfg.sequences} sequences x "
        f"{cfg.length} tasks, planners {','.join(cfg.planners)}; {len(cfg.seeds) - len(todo)} "
        f"done, {len(todo)} to run on "
        f"{'scheduler ' + scheduler if scheduler else f'{n_workers} local workers'}",
        file=sys.stderr,
    )
    threads = 1 if (scheduler or n_workers > 1) else None
    jobs = [ev.ShardJob(str(folder.resolve()), s, cfg.to_json(), threads) for s in todo]
    totals: dict[str, float] = {}
    rows = 0
    t0 = time.perf_counter()
    bar = env_progress_bar(len(jobs), "evaluate")

    def progress(result: dict) -> None:
        nonlocal rows
        rows += result["rows"]
        for k, v in result["planner_seconds"].items():
            totals[k] = totals.get(k, 0.0) + v
        bar.set_postfix_str(f"{rows:,} tasks", refresh=False)
        bar.update(1)

    try:
        for _ in run_shards(
            ev.evaluate_shard, jobs, workers=n_workers, scheduler=scheduler, progress=progress
        ):
            pass
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    per = ", ".join(f"{k} {v:.1f} s" for k, v in totals.items())
    print(
        f"antplan evaluate: {len(jobs)} environments, {rows:,} task executions in {wall:.1f} s"
        f" (worker time per planner: {per or 'none'}); results in {folder}"
    )
    return {"wall": wall, "rows": rows, "planner_seconds": totals}
