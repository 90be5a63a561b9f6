"""A domain's fast exact backend vs Fast Downward: speed on the same problems, costs checked.

Generates ``--problems`` problems from default environments of ``--domain`` (evaluation seeds
20000+, five problems per environment: a random start state, a random task of the
environment's distribution), times Fast Downward (driver subprocess, ``astar(hmax())``) and the
``--backend`` planner (``solve``: search + primitive plan, each problem repeated until the
timing is stable) in the same run, and prints one JSON line. It also measures the cost-only
call and the batch throughput on the anticipatory-cost workload (one state, all its
environment's tasks; one thread), through the planner's capabilities. Exits 1 if any cost
differs. (The ``native_*`` keys name the fast backend, whatever it is.)

Restaurant: the start states are drawn as datagen draws them (``env.sample_states``), the
tasks from P(tau); Fast Downward runs :data:`RESTAURANT_FD` (``astar(hmax())`` times out at 60 s
on service tasks, LM-cut alone on some recipes and iPDB alone on some coffee tasks; the max of
two admissible heuristics is admissible: the same optimal costs). Extra keys:
``fd_search``, ``fd_max_s``, ``fd_unsolved`` (FD calls without a plan), ``all_tasks_median_s``
(the median over states of one call for all of a state's tasks) and the fast backend's
expansions (``native_expanded_median`` / ``_max``, when it reports them).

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

RESTAURANT_FD = "astar(max([lmcut(),ipdb()]))"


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


def restaurant_problems(domain, args, rng: np.random.Generator) -> list:
    """Five problems per environment: datagen's start states (``env.sample_states``), each
    with a task drawn from P(tau)."""
    probs = []
    for e in range((args.problems + 4) // 5):
        env = domain.generate(20000 + args.seed * 1000 + e)
        tasks = [t for t, _ in env.tasks]
        p = np.array([w for _, w in env.tasks])
        for state in env.sample_states(5)[: args.problems - len(probs)]:
            task = tasks[int(rng.choice(len(tasks), p=p / p.sum()))]
            probs.append((env, state, task.goal()))
    return probs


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
    restaurant = args.domain == "restaurant"
    probs = restaurant_problems(domain, args, rng) if restaurant else []
    envs = []
    for i in range(0 if restaurant else args.problems):
        if i % 5 == 0:
            envs.append(domain.generate(20000 + args.seed * 1000 + i // 5))
        env = envs[-1]
        state = env.random_state(rng)
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        probs.append((env, state, task.goal()))

    fd = FastDownward(search=RESTAURANT_FD if restaurant else HMAX)
    native = get_planner(args.backend, domain=args.domain)
    expanded = []
    fd_s, nat_s, cost_s, mismatches = [], [], [], []
    for env, state, goal in probs:
        t0 = time.perf_counter()
        ref = fd.solve(env, state, goal)
        fd_s.append(time.perf_counter() - t0)
        got = native.solve(env, state, goal)
        if "expanded" in got.stats:
            expanded.append(got.stats["expanded"])
        if not ref.solved or got.cost != ref.cost:
            mismatches.append(
                {"env": env.seed, "goal": str(goal), "fd": ref.cost, "native": got.cost}
            )
        nat_s.append(per_call(lambda env=env, s=state, g=goal: native.solve(env, s, g)))
        cost_s.append(per_call(lambda env=env, s=state, g=goal: solve_many(native, env, s, [g])))

    # solve_many on the anticipatory-cost workload: one state, all tasks of its environment.
    n_done, t_many, all_tasks = 0, 0.0, []
    for env, state, _ in probs[::5]:
        goals = [t.goal() for t, _ in env.tasks]
        cost_matrix(native, env, [state], goals)  # compile the goals once
        dt = per_call(lambda env=env, s=state, g=goals: cost_matrix(native, env, [s], g), 0.01)
        n_done += len(goals)
        t_many += dt
        all_tasks.append(dt)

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
    if restaurant:
        out.update(
            {
                "fd_search": fd.search,
                "fd_max_s": float(fd_a.max()),
                "fd_unsolved": sum(1 for x in mismatches if x["fd"] is None),
                "all_tasks_median_s": float(np.median(all_tasks)),
            }
        )
        if expanded:
            out["native_expanded_median"] = float(np.median(expanded))
            out["native_expanded_max"] = int(max(expanded))
    print(json.dumps(out))
    if mismatches:
        print(json.dumps({"mismatch_examples": mismatches[:5]}), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
