"""``antplan demo``: one generated environment and a short task sequence planned myopically."""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

DESCRIPTION = """\
A small end-to-end run on built-in defaults: generate the environment of --seed, draw --tasks
tasks from its task distribution P(tau), and plan them one after the other with Fast Downward
(A* with hmax, the paper's myopic planner), each from the end state of the previous one.

Writes into OUT: env.json, task-K.json (task, start state, plan record, end state), task-K.png
(the plan drawn on its start state), overview.png (all steps side by side and the final state)
and summary.json; prints a table of the costs. OUT is replaced as a whole only when every file
has been written (an existing OUT must be empty or an earlier demo)."""

EPILOG = """\
examples:
  antplan demo -o runs/demo
  antplan demo -o runs/demo-7 --seed 7 --tasks 5
  antplan demo -o runs/demo-native --planner native"""

MARKER = "summary.json"


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "demo",
        help="plan a short task sequence in one environment and draw it",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="N",
        help="environment seed; also seeds the task draw (default: 0)",
    )
    p.add_argument(
        "--tasks",
        type=int,
        default=3,
        metavar="K",
        help="number of tasks in the sequence (default: 3)",
    )
    p.add_argument(
        "--planner",
        choices=("fd", "native", "python"),
        default="fd",
        help="planner (default: fd, as in the paper)",
    )
    p.set_defaults(func=run)


def _check_output(out: Path) -> None:
    from antplan.core.errors import AntplanError

    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / MARKER).is_file())):
        raise AntplanError(f"{out}: exists and is not an empty folder or an earlier antplan demo")


def _replace_dir(tmp: Path, out: Path) -> None:
    """Move the finished folder ``tmp`` onto ``out`` (an old demo there is removed)."""
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
        os.replace(out, old / out.name)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from antplan.commands.env import describe
    from antplan.core.errors import AntplanError
    from antplan.core.io import _UMASK, write_json_atomic
    from antplan.domains.blockworld import generate
    from antplan.domains.blockworld.render import Panel, render_png, render_sequence
    from antplan.planning import get_planner
    from antplan.planning.simulate import validate

    if args.seed < 0:
        raise AntplanError(f"--seed {args.seed}: expected a non-negative integer")
    if not 1 <= args.tasks <= 50:
        raise AntplanError(f"--tasks {args.tasks}: expected 1 to 50")
    out = Path(args.output)
    _check_output(out)
    planner = get_planner(args.planner)
    env = generate(args.seed)
    rng = np.random.default_rng(np.random.SeedSequence([args.seed, 0xDE30]))
    probs = np.array([p for _, p in env.tasks])
    picks = rng.choice(len(env.tasks), size=args.tasks, p=probs / probs.sum())
    sequence = [env.tasks[int(i)][0] for i in picks]

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    os.chmod(tmp, 0o777 & ~_UMASK)
    try:
        write_json_atomic(tmp / "env.json", env.to_json())
        state, rows, panels = env.initial_state, [], []
        for k, task in enumerate(sequence, start=1):
            result = planner.solve(env, state, task.goal())
            if not result.solved:
                why = result.stats.get("message", "")
                raise AntplanError(
                    f"task {k} ({task}): planner {args.planner}: "
                    f"{result.status.value}" + (f" ({why})" if why else "")
                )
            trace = validate(env, state, result.actions, task.goal())
            seconds = float(result.stats.get("seconds", 0.0))
            title = f"task {k}: {task} (cost {result.cost})"
            write_json_atomic(
                tmp / f"task-{k}.json",
                {
                    "task": str(task),
                    "start_state": env.state_to_json(state),
                    "plan": result.to_json(args.planner, seconds),
                    "end_state": env.state_to_json(trace.end),
                },
            )
            render_png(tmp / f"task-{k}.png", env, state, result.actions, title=title)
            panels.append(Panel(state, result.actions, title))
            rows.append((k, str(task), result.cost, len(result.actions), seconds))
            state = trace.end
        panels.append(Panel(state, (), f"after task {len(sequence)}"))
        total = sum(r[2] for r in rows)
        render_sequence(
            tmp / "overview.png",
            env,
            panels,
            columns=min(4, len(panels)),
            title=f"environment {env.seed}: {len(sequence)} tasks, total cost {total}",
        )
        write_json_atomic(
            tmp / MARKER,
            {
                "seed": env.seed,
                "planner": args.planner,
                "tasks": [
                    {"task": r[1], "cost": r[2], "actions": r[3], "seconds": round(r[4], 6)}
                    for r in rows
                ],
                "total_cost": total,
            },
        )
        _replace_dir(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise

    print(describe(env))
    print(f"{'#':>3}  {'task':<20} {'cost':>6} {'actions':>8} {'seconds':>8}")
    for k, task, cost, n, seconds in rows:
        print(f"{k:>3}  {task:<20} {cost:>6} {n:>8} {seconds:>8.2f}")
    print(
        f"total cost {total} over {len(rows)} tasks ({args.planner}); wrote {out}/"
        "{env.json, task-K.json, task-K.png, overview.png, summary.json}"
    )
    return 0
