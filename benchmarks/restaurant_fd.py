"""Fast Downward on the restaurant: solved, timeouts and seconds per task family.

For ``--envs`` generated restaurants (seeds 0, 1, ...), ``--states`` start states each (the
environment's initial state, then ``env.sample_states``) and every task of the chosen
``--families``, runs Fast Downward once per ``--search`` (each call its own temporary
directory and a ``--timeout`` wall-clock limit), replays every plan in ``Env.apply`` (its cost
and the goal checked) and prints one JSON line per (search, family), then one per search over
all families. Seconds are wall clock per call (translator + search), over the solved calls;
``kinds`` gives solved/total per task kind. With several searches, the costs of problems that
two searches solve must agree (both are optimal). Exits 1 on a failed replay or a cost
mismatch. Progress goes to stderr.

    python benchmarks/restaurant_fd.py --envs 2 --states 3 --timeout 60
    python benchmarks/restaurant_fd.py --envs 1 --states 2 --search lmcut --search hmax \\
        --families service,cleaning --timeout 30
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict

import numpy as np

from antplan.domains import get_domain
from antplan.planning import get_planner

SEARCHES = {
    "lmcut": "astar(lmcut())",
    "hmax": "astar(hmax())",
    "ipdb": "astar(ipdb())",
    "lmcut+ipdb": "astar(max([lmcut(),ipdb(max_time=10)]))",
}
"""Short names for ``--search`` (anything else is passed to Fast Downward as it is)."""


def problems(n_envs: int, n_states: int, families: set[str] | None) -> list[tuple]:
    """``(env, state_label, state, task)`` for every env, state and task of ``families``."""
    domain = get_domain("restaurant")
    out = []
    for seed in range(n_envs):
        env = domain.generate(seed)
        states = [env.initial_state, *env.sample_states(max(n_states - 1, 0))][:n_states]
        for i, state in enumerate(states):
            for task, _ in env.tasks:
                if families is None or task.family in families:
                    out.append((env, f"{seed}/{i}", state, task))
    return out


def replay_error(env, state, task, result) -> str | None:
    """Why a solved plan is wrong (inapplicable, other cost, goal unmet), or None."""
    cost = 0
    try:
        for action in result.actions:
            state, c = env.apply(state, action)
            cost += c
    except Exception as exc:  # noqa: BLE001 - any failure is reported, not raised
        return f"replay: {exc}"
    if cost != result.cost:
        return f"replay cost {cost} != planner cost {result.cost}"
    if not env.satisfies(state, task.goal()):
        return "replay: goal not satisfied"
    return None


def summary(rows: list[dict], timeout: float) -> dict:
    """Counts and wall-clock seconds (over solved calls) of some benchmark rows."""
    solved = [r["seconds"] for r in rows if r["status"] == "solved"]
    statuses = Counter(r["status"] for r in rows)
    out = {
        "solved": len(solved),
        "total": len(rows),
        "timeouts": statuses.pop("timeout", 0),
        "timeout_s": timeout,
    }
    statuses.pop("solved", None)
    if statuses:
        out["other"] = dict(statuses)
    if solved:
        q = np.percentile(solved, [50, 95])
        out.update(median_s=round(q[0], 3), p95_s=round(q[1], 3), max_s=round(max(solved), 3))
    return out


def run(search: str, probs: list[tuple], timeout: float) -> tuple[list[dict], list[str]]:
    """One row per problem for one search, and the replay failures."""
    planner = get_planner("fd", domain="restaurant", search=search, time_limit=timeout)
    rows, failures = [], []
    for k, (env, label, state, task) in enumerate(probs):
        result = planner.solve(env, state, task.goal())
        seconds = float(result.stats.get("seconds", 0.0))
        row = {"state": label, "task": str(task), "family": task.family, "kind": task.kind}
        row.update(status=result.status.value, cost=result.cost, seconds=seconds)
        if result.solved:
            why = replay_error(env, state, task, result)
            if why:
                failures.append(f"{search} {label} {task}: {why}")
        rows.append(row)
        print(
            f"[{k + 1}/{len(probs)}] {search} {label} {task}: {row['status']}"
            f" {row['cost']} {seconds:.2f}s",
            file=sys.stderr,
            flush=True,
        )
    return rows, failures


def report(search: str, rows: list[dict], timeout: float) -> None:
    """Print the per-family lines and the overall line of one search."""
    by_family = defaultdict(list)
    for r in rows:
        by_family[r["family"]].append(r)
    for family, fam_rows in by_family.items():
        kinds = defaultdict(lambda: [0, 0])
        for r in fam_rows:
            kinds[r["kind"]][0] += r["status"] == "solved"
            kinds[r["kind"]][1] += 1
        line = {"search": search, "family": family, **summary(fam_rows, timeout)}
        line["kinds"] = {k: f"{s}/{n}" for k, (s, n) in kinds.items()}
        print(json.dumps(line), flush=True)
    print(json.dumps({"search": search, "family": "all", **summary(rows, timeout)}), flush=True)


def mismatches(results: dict[str, list[dict]]) -> list[str]:
    """Problems that two searches both solve at different costs."""
    costs = defaultdict(dict)
    for search, rows in results.items():
        for r in rows:
            if r["status"] == "solved":
                costs[(r["state"], r["task"])][search] = r["cost"]
    return [f"{key}: {c}" for key, c in costs.items() if len(set(c.values())) > 1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="example: python benchmarks/restaurant_fd.py --envs 2 --states 3 --timeout 60",
    )
    ap.add_argument("--envs", type=int, default=2, help="environments, seeds 0.. (default 2)")
    ap.add_argument("--states", type=int, default=3, help="states per environment (default 3)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per call (default 60)")
    ap.add_argument(
        "--search",
        action="append",
        help=f"Fast Downward search or a short name ({', '.join(SEARCHES)}); repeatable"
        " (default lmcut)",
    )
    ap.add_argument("--families", help="comma-separated task families (default all five)")
    args = ap.parse_args(argv)
    if args.envs < 1 or args.states < 1 or args.timeout <= 0:
        ap.error("--envs and --states must be >= 1, --timeout > 0")
    families = set(args.families.split(",")) if args.families else None
    probs = problems(args.envs, args.states, families)
    if not probs:
        ap.error(f"no task of families {args.families}")
    results, failures = {}, []
    for name in args.search or ["lmcut"]:
        search = SEARCHES.get(name, name)
        results[search], failed = run(search, probs, args.timeout)
        failures += failed
        report(search, results[search], args.timeout)
    failures += [f"cost mismatch {m}" for m in mismatches(results)]
    for f in failures:
        print(f"FAIL {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
