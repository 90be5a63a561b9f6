"""A domain's fast exact backend vs Fast Downward: speed on the same problems, costs checked.

Generates ``--problems`` problems from default environments of ``--domain`` (evaluation seeds
20000+, five problems per environment: a random start state, a random task of the
environment's distribution), times Fast Downward (driver subprocess, ``astar(hmax())``) and the
``--backend`` planner (``solve``: search + primitive plan, each problem repeated until the
timing is stable) in the same run, and prints one JSON line. It also measures the cost-only
call and the batch throughput on the anticipatory-cost workload (one state, all its
environment's tasks; one thread), through the planner's capabilities. Exits 1 if any cost
differs. (The ``native_*`` keys name the fast backend, whatever it is.)

    python benchmarks/planner_speed.py --problems 200 --seed 0
    python benchmarks/planner_speed.py --domain blockworld --backend python --problems 20
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from antplan.domains import domain_names, get_domain
from antplan.planning import cost_matrix, get_planner, solve_many
from antplan.planning.fast_downward import HMAX, FastDownward


def per_call(f, min_seconds: float = 0.002) -> float:
    """Seconds per call of ``f``, repeated until ``min_seconds`` have passed (best of 3)."""
    f()
    reps = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(reps):
            f()
        dt = time.perf_counter() - t0
        if dt >= min_seconds:
            break
        reps *= 4
    best = dt / reps
    for _ in range(2):
        t0 = time.perf_counter()
        for _ in range(reps):
            f()
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=200, help="number of problems (default 200)")
    ap.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ap.add_argument("--domain", default="blockworld", choices=domain_names(), help="domain")
    ap.add_argument("--backend", default="native", help="fast backend (default native)")
    args = ap.parse_args(argv)
    if args.problems < 1:
        ap.error("--problems must be >= 1")

    domain = get_domain(args.domain)
    rng = np.random.default_rng(np.random.SeedSequence([args.seed, 0x5EED]))
    envs, probs = [], []
    for i in range(args.problems):
        if i % 5 == 0:
            envs.append(domain.generate(20000 + args.seed * 1000 + i // 5))
        env = envs[-1]
        state = env.random_state(rng)
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        probs.append((env, state, task.goal()))

    fd, native = FastDownward(search=HMAX), get_planner(args.backend, domain=args.domain)
    fd_s, nat_s, cost_s, mismatches = [], [], [], []
    for env, state, goal in probs:
        t0 = time.perf_counter()
        ref = fd.solve(env, state, goal)
        fd_s.append(time.perf_counter() - t0)
        got = native.solve(env, state, goal)
        if not ref.solved or got.cost != ref.cost:
            mismatches.append(
                {"env": env.seed, "goal": str(goal), "fd": ref.cost, "native": got.cost}
            )
        nat_s.append(per_call(lambda env=env, s=state, g=goal: native.solve(env, s, g)))
        cost_s.append(per_call(lambda env=env, s=state, g=goal: solve_many(native, env, s, [g])))

    # solve_many on the anticipatory-cost workload: one state, all tasks of its environment.
    n_done, t_many = 0, 0.0
    for env, state, _ in probs[::5]:
        goals = [t.goal() for t, _ in env.tasks]
        cost_matrix(native, env, [state], goals)  # compile the goals once
        dt = per_call(lambda env=env, s=state, g=goals: cost_matrix(native, env, [s], g), 0.01)
        n_done += len(goals)
        t_many += dt

    fd_a, nat_a = np.array(fd_s), np.array(nat_s)
    out = {
        "problems": len(probs),
        "fd_median_s": float(np.median(fd_a)),
        "fd_p95_s": float(np.percentile(fd_a, 95)),
        "native_median_s": float(np.median(nat_a)),
        "native_p95_s": float(np.percentile(nat_a, 95)),
        "median_ratio": float(np.median(fd_a / nat_a)),
        "native_cost_only_median_s": float(np.median(cost_s)),
        "solve_many_problems_per_s_per_core": n_done / t_many,
        "mismatches": len(mismatches),
        "loadavg_1min": os.getloadavg()[0],
        "seed": args.seed,
    }
    print(json.dumps(out))
    if mismatches:
        print(json.dumps({"mismatch_examples": mismatches[:5]}), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
