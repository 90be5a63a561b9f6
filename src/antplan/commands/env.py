"""``antplan env new`` / ``antplan env show``: generate an environment, draw a scene."""

from __future__ import annotations

import argparse

from antplan.commands._flags import add_config_option, add_domain_option

DESCRIPTION = """\
Environments of a domain (--domain, default blockworld), procedurally generated from an integer
seed. blockworld (paper section VI): regions, locations, blocks, obstacles, the robot's start and
roadmap move costs. restaurant (the ICRA 2025 follow-up, docs/restaurant.md): a kitchen and a
serving room joined by a door, 13 containers, 12 objects, grid shortest-path move costs.

  new   generate the environment of a seed (layout, move costs, initial state and task
        distribution) and write it as JSON
  show  draw an environment, a state of it and optionally a plan from that state as a PNG"""

EPILOG = """\
examples:
  antplan env new --seed 0 -o env.json
  antplan env show env.json -o env.png
  antplan plan env.json --task A:red --json > plan.json
  antplan env show env.json --plan plan.json -o plan.png
  antplan env new --domain restaurant --seed 0 -o restaurant.json"""

NEW_DESCRIPTION = """\
Generate the environment of --seed with the built-in configuration (docs/environment.md) or
the one in --config (a JSON object of the domain's configuration fields, WorldConfig or
RestaurantConfig; missing fields keep their defaults).
The same seed and configuration always give the same bytes.

Seed ranges by convention: training 0-9999, test 10000-19999, evaluation 20000+."""

NEW_EPILOG = """\
examples:
  antplan env new --seed 0 -o env.json
  antplan env new --seed 20000 --config world.json -o runs/env-20000.json
  antplan env new --domain restaurant --seed 3 -o restaurant.json"""

SHOW_DESCRIPTION = """\
Draw an environment as a PNG. Restaurant: rooms, the door, container footprints with their
objects (dirt, water and coffee marked) and the robot's grid path along a plan. Blockworld:
regions as coloured rectangles (slot numbers beside them), blocks
as squares in their colour with their letter (white clutter blocks with a black edge),
obstacles hatched grey, the start as a star and the robot as a black ring around its place.
With --plan, the robot's moves are numbered arrows: dashed grey with an empty hand, solid in the
carried block's colour (labelled N:BLOCK) when carrying. --plan takes the JSON of
'antplan plan --json' or a bare list of actions [["move", "start", "red_0"], ...]."""

SHOW_EPILOG = """\
examples:
  antplan env show env.json -o env.png
  antplan env show env.json --state state.json -o state.png
  antplan env show env.json --plan plan.json -o plan.png --title 'task A:red'"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "env",
        help="generate an environment (new) or draw one (show)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    sub = p.add_subparsers(dest="env_command", metavar="ACTION", required=True)

    new = sub.add_parser(
        "new",
        help="generate the environment of a seed",
        description=NEW_DESCRIPTION,
        epilog=NEW_EPILOG,
        formatter_class=HelpFormatter,
    )
    new.add_argument("--seed", type=int, required=True, metavar="N", help="environment seed")
    add_config_option(new)
    new.add_argument("-o", "--output", required=True, metavar="ENV.json", help="output file")
    add_domain_option(new)
    new.set_defaults(func=run_new)

    show = sub.add_parser(
        "show",
        help="draw an environment, a state and a plan as a PNG",
        description=SHOW_DESCRIPTION,
        epilog=SHOW_EPILOG,
        formatter_class=HelpFormatter,
    )
    show.add_argument("env", metavar="ENV.json", help="environment file")
    show.add_argument(
        "--state",
        metavar="STATE.json",
        help="state to draw (default: the environment's initial state)",
    )
    show.add_argument("--plan", metavar="PLAN.json", help="plan to draw from that state")
    show.add_argument("--title", default=None, help="picture title (default: the seed)")
    show.add_argument("-o", "--output", required=True, metavar="OUT.png", help="output PNG")
    show.set_defaults(func=run_show)


def run_new(args: argparse.Namespace) -> int:
    from antplan.commands._flags import bounded, domain_arg, world_config
    from antplan.core.io import MAX_SEED, check_output_file, write_json_atomic

    domain = domain_arg(args.domain)
    bounded(args.seed, "--seed", 0, MAX_SEED)
    check_output_file(args.output)
    config = world_config(args, domain)
    env = domain.generate(args.seed, config)
    write_json_atomic(args.output, env.to_json())
    print(f"{env.describe()}; wrote {args.output}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from antplan.commands._inputs import load_env, load_plan, load_state
    from antplan.core.errors import AntplanError
    from antplan.core.io import check_output_file
    from antplan.domains import domain_of

    check_output_file(args.output)
    env = load_env(args.env)
    state = load_state(env, args.state)
    actions = load_plan(args.plan) if args.plan else []
    try:
        domain_of(env).render_png(args.output, env, state, actions, title=args.title or "auto")
    except AntplanError as exc:
        if args.plan:
            raise AntplanError(f"{args.plan}: {exc}") from None
        raise
    print(f"wrote {args.output}")
    return 0
