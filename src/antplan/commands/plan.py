"""``antplan plan``: an optimal plan for one task from one state (paper section IV)."""

from __future__ import annotations

import argparse

from antplan.commands._flags import add_backend_option

DESCRIPTION = """\
Plan one task optimally from a state of an environment (default: its initial state) and print
the plan. Backends (--backend): fd (Fast Downward, A* with --search, the paper's "astar(hmax())" by
default; "astar(lmcut())" finds the same optimal costs), native (the C++ exact planner, when
built) and python (its pure-Python reference). The plan is replayed in the simulator before it
is printed. --json prints {"status", "cost", "actions", "planner", "seconds"}.
A status other than solved (unsolvable, timeout, out-of-memory, ...) is an error (exit 2)."""

EPILOG = """\
examples:
  antplan plan env.json --task "A:red,B:blue"
  antplan plan env.json --task A:red --backend fd --search "astar(lmcut())" --json
  antplan plan env.json --task-file task.json --state state.json -o plan.json
  antplan plan env.json --task A:red --backend fd --keep-pddl pddl/ --time-limit 10
  antplan plan restaurant.json --task "serve-coffee mug1 servingtable2"
  antplan plan restaurant.json --task "clear countertop" --backend fd --search "astar(lmcut())"
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "plan",
        help="plan one task optimally",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("env", metavar="ENV.json", help="environment file")
    task = p.add_mutually_exclusive_group(required=True)
    task.add_argument("--task", metavar="TASK", help='task, e.g. "A:red,B:blue" or "clean mug1"')
    task.add_argument("--task-file", metavar="TASK.json", help="task as versioned JSON")
    p.add_argument(
        "--state",
        metavar="STATE.json",
        help="start state (default: the environment's initial state)",
    )
    add_backend_option(
        p, "native when built, else fd; fd with --search, --keep-pddl or --time-limit"
    )
    p.add_argument(
        "--search",
        default=None,
        metavar="CONFIG",
        help='Fast Downward search (default: "astar(hmax())"; fd only)',
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        metavar="S",
        help="planner time limit in seconds (fd only; default: 60)",
    )
    p.add_argument(
        "--keep-pddl",
        metavar="DIR",
        help="keep domain.pddl, problem.pddl, sas_plan and fd.log here (fd only)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument(
        "-o",
        "--output",
        metavar="PLAN.json",
        help="also write the JSON result here (only when solved)",
    )
    p.set_defaults(func=run)


MAX_TIME_LIMIT = 1e6
"""Longest --time-limit in seconds (about 11 days)."""
FD_OPTIONS = (("--search", "search"), ("--keep-pddl", "keep_pddl"), ("--time-limit", "time_limit"))
"""The options only the fd backend takes: flag and the planner option it sets."""


def planner_options(args: argparse.Namespace, name: str) -> dict:
    """The planner options given on the command line, checked against the planner."""
    from antplan.commands._flags import bounded
    from antplan.core.errors import AntplanError

    options: dict = {}
    if args.time_limit is not None:
        bounded(args.time_limit, "--time-limit", 0.0, MAX_TIME_LIMIT, "seconds")
    for flag, key in FD_OPTIONS:
        value = getattr(args, key)
        if value is not None:
            if name != "fd":
                raise AntplanError(f"{flag} applies to --backend fd only, not {name}")
            options[key] = value
    return options


def run(args: argparse.Namespace) -> int:
    import json
    import time

    from antplan.commands._inputs import load_env, load_state, task_arg
    from antplan.core.errors import AntplanError
    from antplan.core.io import check_output_file, check_output_folder, write_json_atomic
    from antplan.domains import domain_of
    from antplan.planning import default_planner_name, get_planner
    from antplan.planning.simulate import validate

    if args.output:
        check_output_file(args.output)
    if args.keep_pddl:
        check_output_folder(args.keep_pddl)
    env = load_env(args.env)
    state = load_state(env, args.state)
    task = task_arg(env, args.task, args.task_file)
    fd_only = any(getattr(args, key) is not None for _, key in FD_OPTIONS)
    domain = domain_of(env).name
    name = args.backend or ("fd" if fd_only else default_planner_name(domain))
    planner = get_planner(name, domain=domain, **planner_options(args, name))
    goal = task.goal()
    t0 = time.perf_counter()
    result = planner.solve(env, state, goal)
    seconds = time.perf_counter() - t0
    if not result.solved:
        why = result.stats.get("message", "")
        raise AntplanError(
            f"planner {name}: {result.status.value} for task {task}" + (f" ({why})" if why else "")
        )
    trace = validate(env, state, result.actions, goal)
    if trace.cost != result.cost:
        raise AntplanError(
            f"planner {name}: reported cost {result.cost} but the plan costs {trace.cost}"
        )
    record = result.to_json(name, seconds)
    if args.output:
        write_json_atomic(args.output, record)
    if args.json:
        print(json.dumps(record))
        return 0
    _print_plan(
        env, state, task, result, trace, "the initial state" if args.state is None else args.state
    )
    print(f"total cost {result.cost} ({name}, {seconds:.2f} s)")
    return 0


def _print_plan(env, state, task, result, trace, start: str) -> None:
    """The plan as a table: one line per action with its cost."""
    where = env.robot_place(state)
    print(
        f"task {task} from {start} (robot at {where}): "
        f"{len(result.actions)} actions, cost {result.cost}"
    )
    for i, (action, before) in enumerate(zip(result.actions, trace.states, strict=False), 1):
        _, cost = env.apply(before, action)
        print(f"{i:>4}  {' '.join(action):<32} {cost:>5}")
