"""The restaurant's two worlds side by side: generation time and attempts, room areas, plan
sides and move costs over seeds, for ``followup`` and ``antplan-v1`` (docs/restaurant.md).

    .venv/bin/python benchmarks/restaurant_world.py --seeds 0:200
    .venv/bin/python benchmarks/restaurant_world.py --seeds 0:200 --followup their-maps.json

``--followup`` adds the same figures for maps the follow-up's own code built (the JSON that
``scripts/followup_reference.py`` writes). Prints one JSON line; ``generate_ms`` is the mean
time of ``generate`` per environment and ``time_ratio`` the followup world's over
antplan-v1's, measured in the same run; ``rooms_redrawn`` counts the followup environments
whose rooms could not be furnished in ``FURNISH_TRIES`` attempts.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.generate import floor_plan, generate
from antplan.domains.restaurant.layout import FURNISH_TRIES

KITCHEN = [c for c in range(m.N_CONTAINERS) if c not in m.TABLES]
OFF = ~np.eye(m.N_PLACES, dtype=bool)


def spread(values, digits: int = 1) -> dict:
    """min / median / max (and p10, p90) of ``values``."""
    a = np.asarray(values, dtype=np.float64)
    q = np.percentile(a, [0, 10, 50, 90, 100])
    return dict(
        zip(("min", "p10", "median", "p90", "max"), np.round(q, digits).tolist(), strict=True)
    )


def cost_figures(costs: list[np.ndarray]) -> dict:
    """Move-cost figures over environments: every off-diagonal entry among the 13 containers
    and the start, and the medians of kitchen-kitchen and kitchen-table moves."""
    every = np.concatenate([c[OFF] for c in costs])
    kk = np.concatenate(
        [c[np.ix_(KITCHEN, KITCHEN)][~np.eye(len(KITCHEN), dtype=bool)] for c in costs]
    )
    kt = np.concatenate([c[np.ix_(KITCHEN, list(m.TABLES))].ravel() for c in costs])
    p = np.percentile(every, [0, 50, 95, 100])
    return {
        "cost_min": round(float(p[0]), 1),
        "cost_median": round(float(p[1]), 1),
        "cost_p95": round(float(p[2]), 1),
        "cost_max": round(float(p[3]), 1),
        "kitchen_kitchen_median": round(float(np.median(kk)), 1),
        "kitchen_table_median": round(float(np.median(kt)), 1),
    }


def world(config: RestaurantConfig, seeds: range) -> dict:
    """Figures of ``config``'s world over ``seeds``."""
    attempts = [floor_plan(seed, config)[1] for seed in seeds]
    kitchen, serving, long_side, short_side, costs = [], [], [], [], []
    seconds, standing, far, lowered = 0.0, 0, 0, 0
    for seed in seeds:
        t0 = time.perf_counter()
        env = generate(seed, config)
        seconds += time.perf_counter() - t0
        (kx0, ky0, kx1, ky1), (sx0, sy0, sx1, sy1) = (r.rect for r in env.layout.rooms)
        kitchen.append((kx1 - kx0) * (ky1 - ky0))
        serving.append((sx1 - sx0) * (sy1 - sy0))
        sides = (max(kx1, sx1) - min(kx0, sx0), max(ky1, sy1) - min(ky0, sy0))
        long_side.append(max(sides))
        short_side.append(min(sides))
        costs.append(env.move_cost)
        raw = np.maximum(np.rint(env.layout.lengths() * config.cost_scale), 1)
        lowered += int((env.move_cost[OFF] < raw[OFF]).sum())
        near = env.layout.robot_radius + 1.5 * env.layout.resolution
        for c, (x0, y0, x1, y1) in enumerate(env.layout.boxes):
            r = env.layout.rooms[1 if c in m.TABLES else 0].rect
            standing += min(x0 - r[0], r[2] - x1, y0 - r[1], r[3] - y1) > config.wall_gap + 1e-9
            ax, ay = env.layout.access[c]
            far += np.hypot(max(x0 - ax, 0, ax - x1), max(y0 - ay, 0, ay - y1)) >= near - 1e-9
    return {
        "generate_ms": round(1000 * seconds / len(seeds), 1),
        "attempts_mean": round(float(np.mean(attempts)), 3),
        "attempts_max": int(max(attempts)),
        "first_attempt": int(sum(a == 1 for a in attempts)),
        "free_standing": f"{standing} of {len(seeds) * m.N_CONTAINERS} footprints",
        "access_widened": int(far),
        "rooms_redrawn": int(sum(a > FURNISH_TRIES for a in attempts))
        if config.world != "antplan-v1"
        else None,
        "kitchen_m2": spread(kitchen),
        "serving_m2": spread(serving),
        "plan_long_m": spread(long_side, 2),
        "plan_short_m": spread(short_side, 2),
        **cost_figures(costs),
        "closure_lowered_pct": round(100 * lowered / (len(seeds) * int(OFF.sum())), 2),
    }


def followup_maps(path: str) -> dict:
    """The same figures for the follow-up's own maps (``scripts/followup_reference.py``)."""
    maps = json.load(open(path))
    places = [*m.CONTAINERS, "initial_robot_pose"]
    costs = [np.array([[d["cost"][a][b] for b in places] for a in places]) for d in maps]
    gaps = [g for d in maps for g in d["wall_gap"].values()]
    return {
        "maps": len(maps),
        # its footprints against a wall stand 0.2-0.25 m from it (sampling.py)
        "free_standing": f"{sum(g > 0.25 + 1e-9 for g in gaps)} of {len(gaps)} footprints",
        "maps_with_a_zero_move": int(sum((c[OFF] == 0).any() for c in costs)),
        "kitchen_m2": spread([d["areas"]["kitchen"] for d in maps]),
        "serving_m2": spread([d["areas"]["servingroom"] for d in maps]),
        "plan_long_m": spread([max(d["sides"]) for d in maps], 2),
        "plan_short_m": spread([min(d["sides"]) for d in maps], 2),
        **cost_figures(costs),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0:200", help="START:STOP (default 0:200)")
    p.add_argument("--followup", default=None, help="the follow-up's maps (JSON)")
    args = p.parse_args()
    lo, hi = (int(v) for v in args.seeds.split(":"))
    seeds = range(lo, hi)
    out = {"seeds": f"{lo}:{hi}"}
    out["antplan-v1"] = world(RestaurantConfig(world="antplan-v1"), seeds)
    out["followup"] = world(RestaurantConfig(world="followup"), seeds)
    out["time_ratio"] = round(out["followup"]["generate_ms"] / out["antplan-v1"]["generate_ms"], 2)
    if args.followup:
        out["followup_code"] = followup_maps(args.followup)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
