"""How far Fast Downward's satisficing searches are from the optimum on restaurant tasks.

The follow-up's myopic planner is satisficing (``ff-astar``, then weighted and greedy
fallbacks). On ``--problems`` seeded (state, task) pairs of held-out maps (datagen's states,
the tasks drawn from P(tau)), each search of ``--search`` plans with Fast Downward and the
native planner gives the optimum; a plan is replayed in the simulator at its cost. Prints one
JSON line: per search the problems solved, the total cost above the optimum in percent with a
95 % bootstrap interval over problems, the share of plans dearer than optimal, the worst ratio
and the median seconds. Each Fast Downward call has its own temporary folder.

    python scripts/satisficing_gap.py
    python scripts/satisficing_gap.py --problems 40 --search "astar(ff())"
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np
from _errors import reporting

from antplan.anticipation.cost import draw_tasks
from antplan.domains import get_domain
from antplan.planning import get_planner
from antplan.planning.simulate import validate

SEARCHES = ("astar(ff())", "lazy_greedy([ff()])", "lazy_wastar([ff()], w=5)")
"""Fast Downward's A* with the FF heuristic (inadmissible), greedy best-first and weighted A*
on FF: the kinds of search the follow-up's myopic planner tries."""


def problems(n: int, maps: int, seed: int):
    """``n`` (env, state, task) triples over ``maps`` held-out maps (seeds 20000+): datagen's
    states of each map, tasks drawn from P(tau) with ``seed``."""
    domain = get_domain("restaurant")
    rng = np.random.default_rng(seed)
    envs = [domain.generate(20000 + k, domain.default_config()) for k in range(maps)]
    states = [env.sample_states(-(-n // maps)) for env in envs]
    out = []
    for i in range(n):
        env = envs[i % maps]
        task = env.tasks[int(draw_tasks(env, rng, 1)[0])][0]
        out.append((env, states[i % maps][i // maps], task))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--problems", type=int, default=60, help="(state, task) pairs (default: 60)")
    p.add_argument("--maps", type=int, default=4, help="held-out maps (default: 4)")
    p.add_argument("--search", action="append", help="a Fast Downward search (repeatable)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    native = get_planner("native", domain="restaurant")
    todo = problems(args.problems, args.maps, args.seed)
    optimum = np.array([native.solve(e, s, t.goal()).cost for e, s, t in todo], dtype=float)
    report: dict = {"problems": len(todo), "maps": args.maps, "seed": args.seed, "searches": {}}
    rng = np.random.default_rng(args.seed)
    for search in args.search or SEARCHES:
        fd = get_planner("fd", domain="restaurant", search=search, time_limit=60.0)
        costs, secs = [], []
        for env, state, task in todo:
            r = fd.solve(env, state, task.goal())
            if not r.solved:
                costs.append(np.nan)
                continue
            costs.append(validate(env, state, r.actions, task.goal()).cost)
            secs.append(r.stats.get("seconds", float("nan")))
        c = np.array(costs)
        ok = ~np.isnan(c)
        if not ok.any():
            report["searches"][search] = {"solved": 0}
            continue
        ratio = c[ok].sum() / optimum[ok].sum()
        draws = rng.integers(0, ok.sum(), size=(2000, ok.sum()))
        boot = c[ok][draws].sum(1) / optimum[ok][draws].sum(1)
        report["searches"][search] = {
            "solved": int(ok.sum()),
            "above_optimum_pct": round(100 * (ratio - 1), 2),
            "ci": [round(100 * (q - 1), 2) for q in np.percentile(boot, [2.5, 97.5])],
            "dearer_share": round(float((c[ok] > optimum[ok]).mean()), 3),
            "worst_ratio": round(float((c[ok] / optimum[ok]).max()), 3),
            "median_s": round(statistics.median(secs), 3) if secs else None,
        }
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(reporting(main))
