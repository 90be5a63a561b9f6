"""Data generation at the paper's scale (section V-B): 250 training + 150 test environments x
200 states (about 1.8 M optimal plans) with ``antplan datagen --workers 2``.

Prints one JSON line: envs, plans, wall_s, plans_per_s, plans_per_s_per_core, and as the
reference measured in the same run the bare planning rate of one core (``task_costs`` on a few
environments in this process) with ``efficiency`` = per-core rate / bare rate (1.0 = no overhead).
Target: wall_s <= 300 on a 2-core machine with the native planner. ``--scale 0.1`` runs a tenth.

    python benchmarks/datagen_speed.py [--scale 1.0] [--workers 2] [--backend native]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def bare_rate(backend: str, n_envs: int = 3, states: int = 200) -> float:
    """Plans per second of task_costs alone, one core, no I/O or process overhead."""
    from antplan.anticipation.cost import task_costs
    from antplan.domains import get_domain
    from antplan.planning import get_planner

    planner = get_planner(backend)
    plans, seconds = 0, 0.0
    for seed in range(5000, 5000 + n_envs):
        env = get_domain().generate(seed)
        st = env.sample_states(states)
        t = time.perf_counter()
        costs = task_costs(env, st, planner)
        seconds += time.perf_counter() - t
        plans += costs.size
    return plans / seconds


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="fraction of the paper's environments")
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--backend", default=None, help="native (default when built) | python | fd")
    ap.add_argument("--keep", default=None, help="keep the data sets in this folder")
    args = ap.parse_args()

    from antplan.experiments.datagen import resolve_backend

    planner = resolve_backend(args.backend)
    n_train, n_test = max(1, round(250 * args.scale)), max(1, round(150 * args.scale))
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="datagen-bench-"))
    runs = [(f"0:{n_train}", root / "train"), (f"10000:{10000 + n_test}", root / "test")]
    for _, out in runs:
        shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    for envs, out in runs:
        cmd = [
            sys.executable,
            "-m",
            "antplan.cli",
            "datagen",
            "--envs",
            envs,
            "--states",
            str(args.states),
            "-o",
            str(out),
            "--workers",
            str(args.workers),
            "--backend",
            planner,
        ]
        subprocess.run(cmd, check=True, stdout=sys.stderr)
    wall = time.perf_counter() - t0
    plans = sum(json.loads((out / "manifest.json").read_text())["plans"] for _, out in runs)
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)
    bare = bare_rate(planner, states=args.states)
    per_core = plans / wall / args.workers
    print(
        json.dumps(
            {
                "envs": n_train + n_test,
                "states": args.states,
                "plans": plans,
                "planner": planner,
                "workers": args.workers,
                "wall_s": round(wall, 2),
                "plans_per_s": round(plans / wall, 1),
                "plans_per_s_per_core": round(per_core, 1),
                "bare_plans_per_s_one_core": round(bare, 1),
                "efficiency": round(per_core / bare, 3),
                "target_wall_s": round(300 * args.scale, 1),
                "target_met": wall <= 300 * args.scale,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
