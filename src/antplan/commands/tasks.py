"""``antplan tasks``: list an environment's task distribution P(tau)."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
List the task distribution P(tau) of an environment. Blockworld (paper section VII): 20-25
tasks, each one or two directives "block X into region R" over non-white blocks and regions,
uniform probabilities. Restaurant (the follow-up's): 41 tasks in five families (service, solid
food, cleaning, clear a surface, organising) with the family weights 10 : 3 : 1.
--json prints a list of {"task": "A:red,B:blue", "probability": p}."""

EPILOG = """\
examples:
  antplan tasks env.json
  antplan tasks env.json --json > tasks.json
  antplan env new --domain restaurant --seed 1 -o r.json && antplan tasks r.json"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "tasks",
        help="list an environment's task distribution",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("env", metavar="ENV.json", help="environment file")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from antplan.commands._inputs import load_env

    env = load_env(args.env)
    if args.json:
        print(json.dumps([{"task": str(t), "probability": p} for t, p in env.tasks], indent=2))
        return 0
    width = max(20, *(len(str(t)) for t, _ in env.tasks))
    print(f"{env.domain} environment {env.seed}: {len(env.tasks)} tasks")
    print(f"{'#':>3}  {'task':<{width}} {'probability':>11}  meaning")
    for i, (task, p) in enumerate(env.tasks, start=1):
        print(f"{i:>3}  {str(task):<{width}} {p:>11.4f}  {env.describe_task(task)}")
    return 0
