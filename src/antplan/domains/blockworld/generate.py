"""Procedural generation of blockworld environments from an integer seed (paper section VI)."""

from __future__ import annotations

import numpy as np

from antplan.core.errors import AntplanError
from antplan.domains.blockworld.config import EXTRA_COLOURS, WorldConfig
from antplan.domains.blockworld.motion import Unreachable, metric_costs, roadmap_distances
from antplan.domains.blockworld.tasks import task_distribution
from antplan.domains.blockworld.world import Block, Env, Location, Region, State

MAX_ATTEMPTS = 50
MARGIN = 15.0
"""Clearance kept between regions, obstacles, the start and the world's border."""


def generate(seed: int, config: WorldConfig | None = None) -> Env:
    """Generate the environment of ``seed``: the same seed and config give the same bytes.

    Layout attempts that overlap or leave a place unreachable are retried with the next draw of
    the same random stream; after :data:`MAX_ATTEMPTS` the error says why.
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise AntplanError(f"seed: expected a non-negative integer, got {seed!r}")
    config = config or WorldConfig()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xB10C]))
    last = "no attempt"
    for _ in range(MAX_ATTEMPTS):
        try:
            return _attempt(int(seed), config, rng)
        except (_Retry, Unreachable) as exc:
            last = str(exc)
    raise AntplanError(
        f"seed {seed}: no valid layout in {MAX_ATTEMPTS} attempts ({last}); "
        "the world may be too small for the configured regions and obstacles"
    )


class _Retry(Exception):
    pass


def _draw(rng: np.random.Generator, bounds: tuple) -> int:
    return int(rng.integers(bounds[0], bounds[1] + 1))


def _overlaps(rect, rects, margin: float) -> bool:
    x0, y0, x1, y1 = rect
    return any(
        x0 < b[2] + margin and b[0] < x1 + margin and y0 < b[3] + margin and b[1] < y1 + margin
        for b in rects
    )


def _place_rect(rng, w, h, size, taken) -> tuple:
    if max(w, h) > size - 2 * MARGIN:
        raise _Retry(f"a region or obstacle of side {max(w, h):g} does not fit in size {size:g}")
    for _ in range(200):
        x0 = rng.uniform(MARGIN, size - MARGIN - w)
        y0 = rng.uniform(MARGIN, size - MARGIN - h)
        rect = (round(x0, 1), round(y0, 1), round(x0 + w, 1), round(y0 + h, 1))
        if not _overlaps(rect, taken, MARGIN):
            return rect
    raise _Retry("could not fit every region and obstacle without overlap")


def _attempt(seed: int, cfg: WorldConfig, rng: np.random.Generator) -> Env:
    """One try at a world; the draws happen in a fixed order (regions, obstacles, start,
    blocks, roadmap, initial state, tasks), so a seed always gives the same world."""
    regions, locations, taken = _regions(cfg, rng)
    obstacles = _obstacles(cfg, rng, taken)
    start = _start(cfg, rng, taken)
    blocks = _blocks(cfg, rng, [r.colour for r in regions], len(locations))
    places = np.array([loc.xy for loc in locations] + [start], dtype=float)
    dist = roadmap_distances(
        places,
        np.array(obstacles, dtype=float).reshape(-1, 4),
        cfg.size,
        rng,
        cfg.roadmap_samples,
        cfg.roadmap_neighbours,
        cfg.robot_radius,
    )
    move_cost = metric_costs(dist, cfg.cost_scale)
    if (move_cost[~np.eye(len(places), dtype=bool)] <= 0).any():
        raise _Retry("two places coincide")
    env = Env(
        seed=seed,
        config=cfg,
        regions=tuple(regions),
        locations=tuple(locations),
        blocks=blocks,
        obstacles=tuple(obstacles),
        start=start,
        move_cost=move_cost,
        initial_state=State((), len(locations)),
    )
    env.initial_state = env.random_state(rng)
    env.tasks = task_distribution(env, rng)
    return env


def _regions(cfg: WorldConfig, rng: np.random.Generator) -> tuple[list, list, list]:
    """Red, blue, the drawn extra colours and white: each a row of slots, placed apart."""
    n_extra = _draw(rng, cfg.extra_regions)
    extra = [
        EXTRA_COLOURS[i] for i in sorted(rng.choice(len(EXTRA_COLOURS), n_extra, replace=False))
    ]
    regions, locations, taken = [], [], []
    pad = cfg.slot_spacing / 2
    for colour in ["red", "blue", *extra, "white"]:
        n = _draw(rng, cfg.white_locations if colour == "white" else cfg.locations_per_region)
        horizontal = bool(rng.integers(2))
        long_side = n * cfg.slot_spacing
        w, h = (long_side, 2 * pad) if horizontal else (2 * pad, long_side)
        rect = _place_rect(rng, w, h, cfg.size, taken)
        taken.append(rect)
        members = []
        for k in range(n):
            c = pad + k * cfg.slot_spacing
            xy = (rect[0] + c, rect[1] + pad) if horizontal else (rect[0] + pad, rect[1] + c)
            members.append(len(locations))
            locations.append(
                Location(f"{colour}_{k}", len(regions), (round(xy[0], 1), round(xy[1], 1)))
            )
        regions.append(Region(colour, colour, rect, tuple(members)))
    return regions, locations, taken


def _obstacles(cfg: WorldConfig, rng: np.random.Generator, taken: list) -> list:
    obstacles = []
    for _ in range(_draw(rng, cfg.obstacles)):
        w, h = (float(v) for v in rng.uniform(*cfg.obstacle_side, size=2))
        rect = _place_rect(rng, w, h, cfg.size, taken)
        taken.append(rect)
        obstacles.append(rect)
    return obstacles


def _start(cfg: WorldConfig, rng: np.random.Generator, taken: list) -> tuple[float, float]:
    for _ in range(200):
        p = rng.uniform(MARGIN, cfg.size - MARGIN, size=2)
        pt = (round(float(p[0]), 1), round(float(p[1]), 1))
        if not _overlaps((pt[0], pt[1], pt[0] + 0.1, pt[1] + 0.1), taken, MARGIN):
            return pt
    raise _Retry("no free spot for the robot's start")


def _blocks(
    cfg: WorldConfig, rng: np.random.Generator, colours: list[str], n_loc: int
) -> tuple[Block, ...]:
    n_blocks = n_loc - _draw(rng, cfg.free_locations)
    n_white = min(_draw(rng, cfg.white_blocks), n_blocks - 1)
    if n_blocks < 2:
        raise AntplanError("config: fewer than two blocks; add locations or reduce free_locations")
    non_white = [c for c in colours if c != "white"]
    block_colours = ["white"] * n_white + [
        non_white[int(rng.integers(len(non_white)))] for _ in range(n_blocks - n_white)
    ]
    order = rng.permutation(n_blocks)
    return tuple(Block(_block_name(i), block_colours[int(order[i])]) for i in range(n_blocks))


def _block_name(i: int) -> str:
    name = ""
    i += 1
    while i:
        i, r = divmod(i - 1, 26)
        name = chr(ord("A") + r) + name
    return name
