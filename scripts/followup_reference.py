"""Figures of the follow-up's restaurant maps, from its own code (docs/restaurant.md).

Runs the follow-up's ``environments/sampling.py`` and ``environments/restaurant.py`` (GitHub
RAIL-group/Task-Planning-Restaurant, branch ``roshan/ant-taskplan-shared``) from an extracted
checkout; nothing of it is copied into antplan. It needs what that code imports (shapely,
scikit-image, scipy, matplotlib), which antplan does not, so run it with a Python that has
them:

    git --git-dir=REPO archive roshan/ant-taskplan-shared modules | tar -x -C /tmp/followup
    python scripts/followup_reference.py /tmp/followup layouts --runs 5 -o layouts.json
    python scripts/followup_reference.py /tmp/followup maps --seeds 0:200 -o maps.json

``layouts``: for each of the 1,940 stored floor plans, how often its generator accepts the plan
on a first attempt (``--runs`` tries), and the deciles of the room areas, raw and weighted by
that rate (the maps its experiments run on). ``maps``: ``RESTAURANT(seed)`` seeded as its
scripts seed it (``random`` and ``numpy``), with its rooms' areas, plan sides and the
``known_cost`` move costs (grid cells); ``benchmarks/restaurant_world.py --followup`` reads
it. Prints one JSON line.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import json
import random
import sys
import types
from pathlib import Path

import numpy as np

KITCHEN = ["fountain", "coffeemachine", "countertop", "breadshelf", "coffeeshelf", "spreadshelf",
           "cutleryshelf", "dishshelf", "cupshelf", "dishwasher", "agent"]  # fmt: skip
SERVING = ["servingtable1", "servingtable2", "servingtable3"]


def load(checkout: Path):
    """The follow-up's ``sampling`` and ``restaurant`` modules, reading its layout files."""
    root = checkout / "modules" / "taskplan" / "taskplan"
    layouts = root / "environments" / "layouts"
    sys.path.insert(0, str(checkout / "modules" / "gridmap"))
    for name in ("taskplan", "taskplan.environments"):  # its package __init__ imports torch
        sys.modules[name] = types.ModuleType(name)
    mods = {}
    for name in ("sampling", "restaurant"):
        spec = importlib.util.spec_from_file_location(
            f"taskplan.environments.{name}", root / "environments" / f"{name}.py"
        )
        mods[name] = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mods[name]
        spec.loader.exec_module(mods[name])
        if name == "sampling":
            _redirect(mods[name], layouts)
        else:  # it imported the loader by name
            mods[name].load_movables = mods["sampling"].load_movables
    return mods["sampling"], mods["restaurant"]


def _redirect(sampling, layouts: Path) -> None:
    """Its loaders read a fixed absolute path; read the checkout's files, with the same
    random draws."""
    samples = json.loads((layouts / "restaurant_samples.json").read_text())
    assets = json.loads((layouts / "assets.json").read_text())
    movables = json.loads((layouts / "movables.json").read_text())
    sampling.SAMPLES = samples
    sampling.load_data = lambda: samples[random.randint(0, len(samples) - 1)]
    sampling.load_assets = lambda: copy.deepcopy(assets)
    sampling.load_movables = lambda: copy.deepcopy(movables)


def area(points) -> float:
    """Shoelace area of a polygon given as ``[(x, z), ...]``."""
    p = np.asarray(points, dtype=np.float64)
    x, z = p[:, 0], p[:, 1]
    return float(abs(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1))) / 2)


def xz(polygon) -> list[tuple[float, float]]:
    return [(q["x"], q["z"]) for q in polygon]


def wall_gap(footprint, room) -> float:
    """Distance from a footprint (its corner points) to the nearest wall of its room (the
    polygon's axis-aligned edges)."""
    f = np.asarray(footprint, dtype=np.float64)
    fx0, fz0, fx1, fz1 = f[:, 0].min(), f[:, 1].min(), f[:, 0].max(), f[:, 1].max()
    best = np.inf
    for (ax, az), (bx, bz) in zip(room, room[1:] + room[:1], strict=True):
        dx = max(0.0, min(ax, bx) - fx1, fx0 - max(ax, bx))
        dz = max(0.0, min(az, bz) - fz1, fz0 - max(az, bz))
        best = min(best, float(np.hypot(dx, dz)))
    return best


def deciles(values, weights=None) -> list[float]:
    """Deciles (0, 10, ..., 100 %) of ``values`` weighted by ``weights`` (default equal)."""
    v = np.asarray(values, dtype=np.float64)
    w = np.ones_like(v) if weights is None else np.asarray(weights, dtype=np.float64)
    keep = w > 0
    v, w = v[keep], w[keep]
    order = np.argsort(v)
    v, cum = v[order], np.cumsum(w[order]) / w.sum()
    idx = [0, *(int(np.searchsorted(cum, q / 10)) for q in range(1, 10)), len(v) - 1]
    return [round(float(v[i]), 1) for i in idx]


def spearman(a, b, w) -> float:
    """Weighted Spearman correlation (weighted Pearson of the ranks)."""
    ra, rb = (np.argsort(np.argsort(x)).astype(np.float64) for x in (a, b))
    w = np.asarray(w, dtype=np.float64)
    ma, mb = np.average(ra, weights=w), np.average(rb, weights=w)
    cov = np.average((ra - ma) * (rb - mb), weights=w)
    return float(
        cov / np.sqrt(np.average((ra - ma) ** 2, weights=w) * np.average((rb - mb) ** 2, weights=w))
    )


class _Rejected(Exception):
    """The generator asked for a second floor plan: it rejected the first."""


def accepted(sampling, layout, runs: int) -> float:
    """How often the follow-up's generator accepts ``layout`` on its first attempt."""
    ok = 0
    for _ in range(runs):
        given = [layout]

        def once(given=given):
            if not given:
                raise _Rejected
            return given.pop()

        sampling.load_data = once
        try:
            sampling.generate_restaurant(0, list(KITCHEN), list(SERVING))
            ok += 1
        except _Rejected:
            pass
    return ok / runs


def layouts_mode(sampling, runs: int) -> dict:
    random.seed(0)
    plans = sampling.SAMPLES
    rate = [accepted(sampling, plan, runs) for plan in plans]
    kitchen = [area(xz(p[0])) for p in plans]
    serving = [area(xz(p[1])) for p in plans]

    def rectangles(room: int) -> int:  # rooms whose area is their bounding box's
        boxes = [np.ptp(np.array(xz(p[room])), axis=0) for p in plans]
        return int(
            sum(
                abs(area(xz(p[room])) - b[0] * b[1]) < 1e-6
                for p, b in zip(plans, boxes, strict=True)
            )
        )

    return {
        "layouts": len(plans), "runs": runs, "accepted_mean": round(float(np.mean(rate)), 3),
        "rectangular_kitchens": rectangles(0), "rectangular_serving_rooms": rectangles(1),
        "never_accepted": int(sum(r == 0 for r in rate)),
        "kitchen_raw": deciles(kitchen), "serving_raw": deciles(serving),
        "kitchen_accepted": deciles(kitchen, rate), "serving_accepted": deciles(serving, rate),
        "spearman_accepted": round(spearman(kitchen, serving, rate), 3),
        "rate": rate,
    }  # fmt: skip


def maps_mode(restaurant, seeds: range) -> list[dict]:
    out = []
    for seed in seeds:
        random.seed(seed)
        np.random.seed(seed)
        r = restaurant.RESTAURANT(seed=seed)
        rooms = {k: xz(v["polygon"]) for k, v in r.rooms.items()}
        every = np.array([p for poly in rooms.values() for p in poly])
        walls = {c["assetId"]: wall_gap(xz(c["polygon"]), rooms[c["loc"]]) for c in r.containers}
        out.append({
            "seed": seed,
            "areas": {k: round(area(v), 3) for k, v in rooms.items()},
            "sides": [round(float(np.ptp(every[:, i])), 3) for i in (0, 1)],
            "wall_gap": {k: round(v, 3) for k, v in walls.items()},
            "cost": {a: {b: float(c) for b, c in row.items()} for a, row in r.known_cost.items()},
        })  # fmt: skip
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkout", type=Path, help="folder holding the branch's modules/")
    p.add_argument("mode", choices=("layouts", "maps"))
    p.add_argument("--runs", type=int, default=5, help="layouts: tries per stored plan")
    p.add_argument("--seeds", default="0:200", help="maps: START:STOP")
    p.add_argument("-o", "--out", type=Path, required=True)
    args = p.parse_args()
    sampling, restaurant = load(args.checkout)
    if args.mode == "layouts":
        result = layouts_mode(sampling, args.runs)
        summary = {k: v for k, v in result.items() if k != "rate"}
    else:
        lo, hi = (int(v) for v in args.seeds.split(":"))
        result = maps_mode(restaurant, range(lo, hi))
        summary = {"maps": len(result)}
    args.out.write_text(json.dumps(result))
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
