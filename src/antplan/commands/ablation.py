"""``antplan ablation``: where anticipation pays, over a world field x candidate generators."""

from __future__ import annotations

import argparse
from pathlib import Path

from antplan.commands._flags import add_domain_option

DESCRIPTION = """\
Run the ablation of docs/beyond-alg1.md into OUT: for every value of one world configuration
field (--vary; blockworld default cost_scale=0.25,1,5,25), data sets and an estimator trained
under that world, then one evaluation per candidate generator (--generators; default
alg1,wide:1,clear:1) with the policies myopic, ap and oracle-ap on the same sequences. Writes
OUT/report/ablation.md (improvements over myopic with environment-level 95 % intervals, the
fraction of the oracle's gain the learned A.P. reaches, paired contrasts against Alg. 1,
candidates and milliseconds per decision), ablation.json and ablation_gain.png. Re-running the
same command resumes; 'antplan report OUT -o DIR' redraws the report from the runs.

Scales: smoke (the tests' sizes), small (40+10 environments x 100 states, 5 epochs; 16 x 20 x
10 evaluated, oracle on all; about 10 min on 2 cores), paper (reproduce's paper sizes)."""

EPILOG = """\
examples:
  antplan ablation --scale small -o runs/ablation
  antplan ablation --scale smoke --vary cost_scale=1,5 --generators alg1,wide:1 -o /tmp/abl"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "ablation",
        help="gain over a world field x candidate generators",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--scale",
        choices=("smoke", "small", "paper"),
        default="small",
        help="sizes of every run (default: small)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="ablation folder")
    p.add_argument(
        "--vary",
        default=None,
        metavar="FIELD=V1,V2,...",
        help="world config field and its values (default: the domain's axis)",
    )
    p.add_argument(
        "--generators",
        default="alg1,wide:1,clear:1",
        metavar="LIST",
        help="candidate generators, comma-separated (default: %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="training and evaluation seed")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the scale's)",
    )
    add_domain_option(p)
    p.set_defaults(func=run)


def _vary(text: str | None, domain: str) -> tuple[str, tuple[float, ...]]:
    from antplan.core.errors import AntplanError
    from antplan.experiments.ablation import default_axis

    if text is None:
        return default_axis(domain)
    field, _, values = text.partition("=")
    try:
        nums = tuple(float(v) for v in values.split(",") if v.strip())
    except ValueError:
        nums = ()
    if not field.strip() or not nums or len(set(nums)) != len(nums):
        raise AntplanError(f"--vary {text}: expected FIELD=V1,V2,... with distinct numbers")
    return field.strip(), nums


def run(args: argparse.Namespace) -> int:
    from antplan.commands._flags import bounded, check_workers_arg, domain_arg
    from antplan.commands._parallel import ShardBars
    from antplan.core.errors import AntplanError
    from antplan.core.io import MAX_SEED, check_output_folder
    from antplan.experiments.ablation import SIZES, AblationConfig, run_ablation

    domain = domain_arg(args.domain)
    field, values = _vary(args.vary, domain.name)
    bounded(args.seed, "--seed", 0, MAX_SEED)
    check_workers_arg(args.workers)
    gens = tuple(g.strip() for g in args.generators.split(",") if g.strip())
    try:
        cfg = AblationConfig(SIZES[args.scale], field, values, gens, args.seed, domain.name)
    except AntplanError as exc:
        raise AntplanError(f"--generators/--vary: {exc}") from None
    check_output_folder(args.output)
    bars = ShardBars()
    try:
        run_ablation(cfg, args.output, workers=args.workers, progress=bars)
    finally:
        bars.close()
    print((Path(args.output) / "report" / "ablation.md").read_text(), end="")
    return 0
