"""The restaurant's native exact planner on crowded states: worst and median seconds per plan.

Over ``--envs`` default-config maps (seeds 20000, 20005, ...: 20005 is the map of issue 24's
failures), a seeded set of crowded states:

* all 12 objects on each of the 13 containers, robot at the start, in three variants: clean,
  dry and empty; every washable dirty with the tank full and both jars filled; the same with
  the robot at that container holding one object (round robin over the objects);
* ``--random`` random crowded states: 6-12 objects on one container, the rest on a second one
  (p 0.6) or anywhere, each washable dirty with p 0.5, each fillable holding water with p 0.3,
  a cup or mug holding coffee with p 0.2, the tank full with p 0.5, the sandwich and the fruit
  bowl with p 0.2, one object held with p 0.3, the robot anywhere;

and per state every one of the 41 tasks and ``--exact`` exact-state goals
(``env.state_goal``, what ``plan_ends`` plans): candidates of random tasks from that state,
``env.alternate_goal_states(..., "followup:1")``, as the oracle and A.P. plan them, and the first
leg of a preparation's plan (``env.stepping_stones``, at most 6 objects, toward 40 annealing
proposals from the state, ``env.relocate``). Each goal is
compiled first, then planned once with ``NativePlanner.solve`` (timed: search and plan), and
the plan is replayed in the simulator at its cost (exit 1 otherwise, or if a search gives up).

The reference, in the same run: the median seconds per plan of the 41 tasks from ordinary
states (``env.sample_states``, what datagen labels; ``--ordinary`` per map). Prints one JSON line:
plans, worst and median seconds per plan, the worst case named (map, state, goal), p99, the
largest search's peak bytes, the process's peak memory (``ru_maxrss``), the reference median and
the ratios of the crowded median and worst to it, and the sum of the optimal costs (the same
bytes on every run; the seconds are not).

    python benchmarks/restaurant_crowded.py
    python benchmarks/restaurant_crowded.py --envs 1 --random 10 --exact 4
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time

import numpy as np

from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.planners.native import NativePlanner, compile_goal
from antplan.domains.restaurant.state import State
from antplan.planning.simulate import validate

MAPS = (20005, 20000, 20001, 20002, 20003, 20004)


def piles(variant: int) -> list[State]:
    """All 12 objects on each container: clean and dry; dirty, tank and jars full; held."""
    out = []
    for c in range(m.N_CONTAINERS):
        where = [c] * m.N_OBJECTS
        if variant == 0:
            out.append(State(tuple(where), m.START))
        elif variant == 1:
            out.append(State(tuple(where), m.START, -1, m.WASHABLE, m.JARS, 0, True))
        else:
            held = c % m.N_OBJECTS
            where[held] = -1
            out.append(State(tuple(where), c, held, m.WASHABLE, 0, 0, c % 2 == 0))
    return out


def crowded(rng: np.random.Generator) -> State:
    """A random crowded state (the module doc)."""
    k = int(rng.integers(6, 13))
    first, second = (int(c) for c in rng.integers(m.N_CONTAINERS, size=2))
    rest = [second if rng.random() < 0.6 else int(rng.integers(m.N_CONTAINERS)) for _ in range(12)]
    where = [first if i < k else rest[i] for i in range(m.N_OBJECTS)]
    where = [where[int(i)] for i in rng.permutation(m.N_OBJECTS)]
    dirty = sum(1 << o for o in m.bits(m.WASHABLE) if rng.random() < 0.5)
    water = sum(1 << o for o in m.bits(m.FILLABLE) if rng.random() < 0.3)
    coffee = sum(1 << o for o in m.bits(m.DRINKWARE & ~water) if rng.random() < 0.2)
    robot, held = int(rng.integers(m.N_PLACES)), -1
    if rng.random() < 0.3:
        held = int(rng.integers(m.N_OBJECTS))
        where[held] = -1
        robot = robot if robot != m.START else int(rng.integers(m.N_CONTAINERS))
    flags = (bool(rng.random() < 0.5), bool(rng.random() < 0.2), bool(rng.random() < 0.2))
    return State(tuple(where), robot, held, dirty, water, coffee, *flags)


def exact_goals(env, planner, state: State, rng: np.random.Generator, n: int) -> list:
    """``n`` exact goals: candidates (followup:1) of random tasks from ``state``, and the
    first leg (at most 6 objects) of a preparation's plan to 40 annealing proposals away."""
    target = state if state.held < 0 else env.settle(state)
    for _ in range(40):
        target = env.relocate(target, rng)
    out = [("exact: a preparation leg", env.state_goal(env.stepping_stones(state, target, 6)[0]))]
    for _ in range(4 * n):
        if len(out) >= n:
            break
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        plan = planner.solve(env, state, task.goal())
        if not plan.solved:
            continue
        end = env.plan_end(state, plan.actions)
        cands = env.alternate_goal_states(state, task, plan.actions, end, 5000, "followup:1")
        pick = cands[int(rng.integers(len(cands)))]
        out.append((f"exact: a candidate of {task}", env.state_goal(pick)))
    return out


def timed_plans(env, planner, state: State, goals, label: str, failures: list) -> list[tuple]:
    """(seconds, label, goal name, cost, peak bytes) of one plan per goal, replayed."""
    out = []
    for name, goal in goals:
        compile_goal(env, goal)
        t0 = time.perf_counter()
        r = planner.solve(env, state, goal)
        dt = time.perf_counter() - t0
        if r.solved and validate(env, state, r.actions, goal).cost != r.cost:
            failures.append(f"{label}, {name}: the plan does not replay at cost {r.cost}")
        if r.stats.get("message"):
            failures.append(f"{label}, {name}: {r.stats['message']}")
        out.append((dt, label, name, -1 if r.cost is None else r.cost, r.stats["peak_bytes"]))
    return out


def ordinary_median(planner, envs, n: int) -> float:
    """Median seconds per plan of every task from ``n`` datagen states per map."""
    times = []
    for env in envs:
        goals = [t.goal() for t, _ in env.tasks]
        for g in goals:
            compile_goal(env, g)
        for s in env.sample_states(n):
            for g in goals:
                t0 = time.perf_counter()
                planner.solve(env, s, g)
                times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=2, help="maps (default 2: 20005, 20000)")
    ap.add_argument("--random", type=int, default=40, help="random crowded states per map")
    ap.add_argument("--exact", type=int, default=6, help="exact goals per state (default 6)")
    ap.add_argument("--ordinary", type=int, default=50, help="reference states per map")
    ap.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ap.add_argument("--top", type=int, default=0, help="print the slowest N plans to stderr")
    args = ap.parse_args(argv)
    domain = get_domain("restaurant")
    envs = [domain.generate(s, domain.default_config()) for s in MAPS[: args.envs]]
    planner = NativePlanner()
    rows, failures = [], []
    for env in envs:
        rng = np.random.default_rng([args.seed, env.seed])
        states = [*piles(0), *piles(1), *piles(2), *(crowded(rng) for _ in range(args.random))]
        tasks = [(str(t), t.goal()) for t, _ in env.tasks]
        for i, s in enumerate(states):
            goals = tasks + exact_goals(env, planner, s, rng, args.exact)
            rows += timed_plans(env, planner, s, goals, f"map {env.seed}, state {i}", failures)
    reference = ordinary_median(planner, envs, args.ordinary)
    seconds = np.array([r[0] for r in rows])
    worst = max(rows)
    median = float(np.median(seconds))
    out = {
        "plans": len(rows),
        "worst_s": round(float(worst[0]), 4),
        "worst_case": f"{worst[1]}, {worst[2]}",
        "median_s": round(median, 7),
        "p99_s": round(float(np.percentile(seconds, 99)), 5),
        "search_peak_mb": round(max(r[4] for r in rows) / 2**20, 1),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "ordinary_median_s": round(reference, 7),
        "median_ratio": round(median / reference, 2),
        "worst_ratio": round(float(worst[0]) / reference, 1),
        "cost_sum": int(sum(r[3] for r in rows)),
        "unsolvable": sum(r[3] < 0 for r in rows),
        "failures": len(failures),
        "seed": args.seed,
    }
    print(json.dumps(out))
    for f in failures[:10]:
        print(f, file=sys.stderr)
    if args.top:
        for r in sorted(rows, reverse=True)[: args.top]:
            print(f"{r[0]:.4f} s, {r[4] / 2**20:.1f} MB: {r[1]}, {r[2]}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
