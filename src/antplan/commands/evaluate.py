"""``antplan evaluate``: solve paired task sequences with each planner (paper section VII)."""

from __future__ import annotations

import argparse

from antplan.commands._flags import (
    Deprecated,
    add_ap_options,
    add_backend_option,
    add_candidates_option,
    add_config_option,
    add_domain_option,
    add_horizon_options,
)
from antplan.commands._parallel import add_parallel_options

DESCRIPTION = """\
Evaluate sequence policies on task sequences (paper section VII, Table I). For every environment
seed in --envs, --sequences sequences of --length tasks drawn from the environment's task
distribution; every policy sees the same environments, start states (random placement, robot at
the start) and task sequences. Policies: myopic (optimal plan per task), ap (Alg. 1 with the learned
estimate), prep-myopic and prep-ap (after task-free preparation), oracle-ap and oracle-prep
(the exact V_AP in place of the estimate; --oracle-envs K runs them on the first K environments).

One row per executed task in OUT/shards/env-<seed>.parquet; OUT/config.json records the
configuration. A re-run skips finished environments; a folder made with another configuration
is refused (or restarted with --force). Summarise with 'antplan report OUT'."""

EPILOG = """\
examples:
  antplan evaluate --model model.pt --envs 20000:20032 --sequences 100 --length 10 -o results
  antplan evaluate --model model.pt --envs 20000:20004 --sequences 10 \\
      --policies myopic,ap,oracle-ap -o /tmp/results --workers 2
  antplan evaluate --envs 20000:20002 --policies myopic,oracle-ap --sequences 5 -o /tmp/oracle
  antplan evaluate --model model.pt --envs 20000:20008 --policies myopic,ap,oracle-ap \\
      --candidates wide:1 -o /tmp/wide"""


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
        help="estimator checkpoint (antplan train); needed by ap and the prep policies",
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
        "--policies",
        default="myopic,ap,prep-myopic,prep-ap,oracle-ap",
        metavar="LIST",
        help="comma-separated sequence policies (default: %(default)s)",
    )
    p.add_argument(
        "--planners",
        dest="policies",
        action=Deprecated,
        new="--policies",
        metavar="LIST",
        help="deprecated spelling of --policies",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="results folder")
    _add_experiment_options(p)
    p.set_defaults(func=run)


def _add_experiment_options(p: argparse.ArgumentParser) -> None:
    """Seed, oracle, preparation, backend, world, parallelism and --force options."""
    p.add_argument("--seed", type=int, default=0, help="experiment seed (default: 0)")
    p.add_argument(
        "--oracle-envs",
        type=int,
        default=None,
        metavar="K",
        help="run the oracle policies on the first K environments only",
    )
    p.add_argument(
        "--prep-iterations",
        type=int,
        default=200,
        metavar="N",
        help="preparation rounds: hill-climbing rounds, or annealing steps with --prep-method"
        " anneal (default: 200; the follow-up anneals for 5000)",
    )
    add_ap_options(p)
    p.add_argument(
        "--prep-method",
        choices=("hill-climb", "anneal"),
        default="hill-climb",
        help="preparation of the prep policies: the paper's hill-climbing, or the restaurant"
        " follow-up's simulated annealing (T0 1000, cooling 0.99; the domain's relocate moves)"
        " (default: %(default)s)",
    )
    add_backend_option(p, "native when built, else python")
    add_candidates_option(p)
    add_horizon_options(p)
    p.add_argument(
        "--task-mix",
        choices=("ptau", "family"),
        default="ptau",
        help="tasks of a sequence: i.i.d. from P(tau) (the paper's), or the domain's family mix"
        " per sequence (restaurant: the follow-up's 20/3/5/3/9 per 40, shuffled)"
        " (default: %(default)s)",
    )
    add_domain_option(p)
    add_config_option(p)
    add_parallel_options(p, "the environments")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace results made by another configuration, and evaluate a model trained "
        "under another world config than --config's",
    )


def run(args: argparse.Namespace) -> int:
    from antplan.commands import _flags as flags
    from antplan.commands._flags import cli_errors, domain_arg, world_config
    from antplan.commands._parallel import ShardBars
    from antplan.core.errors import AntplanError
    from antplan.core.io import check_output_folder
    from antplan.experiments.datagen import resolve_backend
    from antplan.experiments.evaluate import ExperimentConfig, WorldMismatch, run_evaluation

    domain = domain_arg(args.domain)
    seeds = flags.seeds_arg(args.envs)
    _check_numbers(args)
    check_output_folder(args.output)
    bars = ShardBars()
    with cli_errors():
        world = world_config(args, domain)
        cfg = ExperimentConfig(
            envs=(seeds.start, seeds.stop),
            sequences=args.sequences,
            length=args.length,
            policies=tuple(p.strip() for p in args.policies.split(",") if p.strip()),
            model=_model_path(args.model),
            model_sha256=_model_sha256(args.model),
            seed=args.seed,
            oracle_envs=args.oracle_envs,
            prep_iterations=args.prep_iterations,
            backend=resolve_backend(args.backend, domain.name),
            world=world.to_json() if world is not None else None,
            domain=domain.name,
            candidates=args.candidates,
            horizon=args.horizon,
            horizon_samples=args.horizon_samples,
            task_mix=args.task_mix,
            prep_method=args.prep_method,
            ap_weight=args.ap_weight,
            accept=args.accept,
        )
        flags.check_scheduler(args.scheduler)
        try:
            summary = run_evaluation(
                cfg,
                args.output,
                args.workers,
                args.scheduler,
                force=args.force,
                progress=bars,
                scheduler_timeout=args.scheduler_timeout,
                force_world=args.force,
            )
        except WorldMismatch as exc:
            raise AntplanError(exc.advice("--force")) from None
        finally:
            bars.close()
    print(f"antplan evaluate: {summary}")
    return 0


def _check_numbers(args: argparse.Namespace) -> None:
    """Every numeric option within its range (before anything is created)."""
    from antplan.commands._flags import MEMORY, bounded, check_workers_arg
    from antplan.core.io import MAX_SEED
    from antplan.experiments.datagen import MAX_ENVS

    bounded(args.sequences, "--sequences", 1, 100_000, MEMORY)
    bounded(args.length, "--length", 1, 10_000, MEMORY)
    bounded(args.seed, "--seed", 0, MAX_SEED)
    bounded(args.prep_iterations, "--prep-iterations", 0, 100_000)
    bounded(args.horizon, "--horizon", 1, 10)
    bounded(args.horizon_samples, "--horizon-samples", 1, 100_000)
    if args.oracle_envs is not None:
        bounded(args.oracle_envs, "--oracle-envs", 0, MAX_ENVS)
    check_workers_arg(args.workers)


def _model_path(model: str | None) -> str | None:
    from pathlib import Path

    return str(Path(model).resolve()) if model else None


def _model_sha256(model: str | None) -> str | None:
    from antplan.core.errors import AntplanError
    from antplan.core.io import file_sha256

    if not model:
        return None
    try:
        return file_sha256(model)
    except AntplanError as exc:
        raise AntplanError(f"--model {exc}") from None
