"""``antplan demo``: one generated environment and a short task sequence planned myopically."""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

from antplan.commands._flags import add_backend_option, add_domain_option

DESCRIPTION = """\
A small end-to-end run on built-in defaults: generate the environment of --seed (of --domain),
draw --tasks tasks from its task distribution P(tau), and plan them one after the other with
Fast Downward (the paper's myopic planner: A* with hmax in the blockworld, with LM-cut in the
restaurant), each from the end state of the previous one.

Writes into OUT: env.json, task-K.json (task, start state, plan record, end state), task-K.png
(the plan drawn on its start state), overview.png (all steps side by side and the final state)
and summary.json; prints a table of the costs. OUT is replaced as a whole only when every file
has been written (an existing OUT must be empty or an earlier demo)."""

EPILOG = """\
examples:
  antplan demo -o runs/demo
  antplan demo -o runs/demo-7 --seed 7 --tasks 5
  antplan demo -o runs/demo-native --backend native
  antplan demo -o runs/demo-restaurant --domain restaurant --backend native --tasks 6"""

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
    add_domain_option(p)
    add_backend_option(p, "fd, as in the paper")
    p.set_defaults(func=run, backend="fd")


def _check_output(out: Path) -> None:
    """OUT must be absent, an empty folder or an earlier demo, and replaceable: a real folder
    (not a symbolic link) in a writable parent."""
    from antplan.core.errors import AntplanError
    from antplan.core.io import check_output_folder

    if os.path.lexists(out) and not out.is_symlink() and out.is_dir():
        if any(out.iterdir()) and not (out / MARKER).is_file():
            raise AntplanError(
                f"{out}: exists and is not an empty folder or an earlier antplan demo"
            )
    check_output_folder(out, replaced=True)


def _replace_dir(tmp: Path, out: Path) -> None:
    """Move the finished folder ``tmp`` onto ``out`` (an old demo there is removed); on
    failure the old demo is put back and nothing else is left behind."""
    from antplan.core.errors import AntplanError

    old = None
    try:
        if os.path.lexists(out):
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, old / out.name)
        os.replace(tmp, out)
    except OSError as exc:
        if old is not None:
            if (old / out.name).exists() and not os.path.lexists(out):
                os.replace(old / out.name, out)
            shutil.rmtree(old, ignore_errors=True)
        raise AntplanError(f"{out}: cannot write here ({exc.strerror or exc})") from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _plan_sequence(env, planner, name: str, sequence: list) -> tuple[list, list, list]:
    """Plan ``sequence`` from the initial state: (steps, panels, rows); a step is the
    ``task-K.json`` document with the plan's actions, a row ``(k, task, cost, n_actions, s)``."""
    from antplan.core.domain import Panel
    from antplan.core.errors import AntplanError
    from antplan.planning.simulate import validate

    state, steps, panels, rows = env.initial_state, [], [], []
    for k, task in enumerate(sequence, start=1):
        result = planner.solve(env, state, task.goal())
        if not result.solved:
            why = result.stats.get("message", "")
            raise AntplanError(
                f"task {k} ({task}): planner {name}: "
                f"{result.status.value}" + (f" ({why})" if why else "")
            )
        trace = validate(env, state, result.actions, task.goal())
        seconds = float(result.stats.get("seconds", 0.0))
        doc = {
            "task": str(task),
            "start_state": env.state_to_json(state),
            "plan": result.to_json(name, seconds),
            "end_state": env.state_to_json(trace.end),
        }
        steps.append((doc, state, result.actions))
        panels.append(Panel(state, result.actions, f"task {k}: {task} (cost {result.cost})"))
        rows.append((k, str(task), result.cost, len(result.actions), seconds))
        state = env.settle(trace.end)
    panels.append(Panel(state, (), f"after task {len(sequence)}"))
    return steps, panels, rows


def _write_demo(folder: Path, env, name: str, steps: list, panels: list, rows: list) -> int:
    """Write every file of the demo into ``folder``; return the total cost."""
    from antplan.core.io import write_json_atomic
    from antplan.domains import domain_of

    domain = domain_of(env)
    write_json_atomic(folder / "env.json", env.to_json())
    for k, ((doc, state, actions), panel) in enumerate(zip(steps, panels, strict=False), 1):
        write_json_atomic(folder / f"task-{k}.json", doc)
        domain.render_png(folder / f"task-{k}.png", env, state, actions, title=panel.title)
    total = sum(r[2] for r in rows)
    domain.render_sequence(
        folder / "overview.png",
        env,
        panels,
        title=f"environment {env.seed}: {len(steps)} tasks, total cost {total}",
        columns=min(4, len(panels)),
    )
    tasks = [{"task": r[1], "cost": r[2], "actions": r[3], "seconds": round(r[4], 6)} for r in rows]
    summary = {"seed": env.seed, "planner": name, "tasks": tasks, "total_cost": total}
    write_json_atomic(folder / MARKER, summary)
    return total


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from antplan.anticipation.cost import draw_tasks
    from antplan.commands._flags import bounded, domain_arg
    from antplan.core.errors import AntplanError
    from antplan.core.io import _UMASK, MAX_SEED
    from antplan.planning import get_planner

    bounded(args.seed, "--seed", 0, MAX_SEED)
    bounded(args.tasks, "--tasks", 1, 50)
    domain = domain_arg(args.domain)
    out = Path(args.output)
    _check_output(out)
    planner = get_planner(args.backend, domain=domain.name)
    env = domain.generate(args.seed)
    rng = np.random.default_rng(np.random.SeedSequence([args.seed, 0xDE30]))
    sequence = [env.tasks[int(i)][0] for i in draw_tasks(env, rng, args.tasks)]
    # Plan before creating any folder: a planner failure leaves nothing behind.
    steps, panels, rows = _plan_sequence(env, planner, args.backend, sequence)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise AntplanError(f"{out}: cannot write here ({exc.strerror or exc})") from None
    os.chmod(tmp, 0o777 & ~_UMASK)
    try:
        total = _write_demo(tmp, env, args.backend, steps, panels, rows)
        _replace_dir(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(env.describe())
    width = max(20, *(len(r[1]) for r in rows))
    print(f"{'#':>3}  {'task':<{width}} {'cost':>6} {'actions':>8} {'seconds':>8}")
    for k, task, cost, n, seconds in rows:
        print(f"{k:>3}  {task:<{width}} {cost:>6} {n:>8} {seconds:>8.2f}")
    print(
        f"total cost {total} over {len(rows)} tasks ({args.backend}); wrote {out}/"
        "{env.json, task-K.json, task-K.png, overview.png, summary.json}"
    )
    return 0
