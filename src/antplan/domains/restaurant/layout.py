"""The restaurant's floor plan: two rooms, a door, container footprints, access points, costs.

A plan is a kitchen and a serving room, axis-aligned rectangles side by side (the serving room
adjoins the kitchen's east wall), joined by a door on the shared wall. Every container has a
rectangular footprint standing near a wall of its room (kitchen containers in the kitchen, the
serving tables in the serving room) and an access point: a cell next to its footprint, closest
to the footprint's centre, where the robot stands at least ``robot_radius`` clear of walls and
footprints. The robot's start pose is such a cell in the kitchen.

Occupancy grid of the move costs: cells of side ``resolution``, cell ``(i, j)`` centred at
``((i + 1/2) r, (j + 1/2) r)``; obstacles are inflated by ``inflation`` (the robot's radius in
the antplan-v1 world, 0 in the follow-up's). A cell is free when its centre lies at least
``inflation`` inside a room (strictly inside when 0) or in the door's opening, and farther
than ``inflation`` from every footprint (outside it when 0). The robot moves between
8-connected free cells (a step costs 1, a diagonal sqrt 2) and never crosses the shared wall
outside the door's segment. With ``inflation`` 0 the robot is a point: a diagonal step may
touch a footprint's corner, as a geometric shortest path does; otherwise it may not cut an
occupied corner. A move's cost is ``round(length / resolution * cost_scale)`` (at least 1),
closed under the triangle inequality (Floyd-Warshall) so it is a metric.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from antplan.core.errors import AntplanError
from antplan.core.io import Fields
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import MAX_CELLS, RANGES, RestaurantConfig

Rect = tuple[float, float, float, float]
"""Axis-aligned rectangle ``(x0, y0, x1, y1)``, metres, ``x0 < x1`` and ``y0 < y1``."""
Point = tuple[float, float]

MAX_ATTEMPTS = 50
"""Floor plans drawn before generation gives up."""
ACCESS_REACH = 1.0
"""Followup: how far from its footprint an access point may be sought when none is near (the
follow-up widens its search the same way, ``environments/restaurant.py``)."""
FURNISH_TRIES = 10
"""Followup attempts (footprints, access points, start) on the same rooms before new rooms."""
FOOTPRINT_TRIES = 200
"""Positions tried for one footprint within one attempt."""
ROOMS = ("kitchen", "servingroom")
MAX_COORD = 1000.0
"""Largest coordinate a layout file may hold (metres)."""
_EPS = 1e-9


@dataclass(frozen=True)
class Room:
    name: str
    rect: Rect


class _Retry(Exception):
    """This attempt's draw does not give a valid plan; draw again."""


@dataclass(frozen=True)
class Layout:
    """A floor plan (see the module doc); the grid and its shortest paths are cached."""

    rooms: tuple[Room, ...]
    door: tuple[Point, Point]
    """The door's segment ``((x, y0), (x, y1))`` on the shared wall."""
    boxes: tuple[Rect, ...]
    """One footprint per container, :data:`model.CONTAINERS` order."""
    access: tuple[Point, ...]
    """One access point per place, :data:`model.PLACES` order (index 13: the start pose)."""
    resolution: float
    robot_radius: float
    inflation: float
    """How far the move-cost grid's obstacles are inflated (module doc)."""

    # -- the grid ---------------------------------------------------------------------------
    @cached_property
    def shape(self) -> tuple[int, int]:
        """``(nx, ny)`` cells covering every room from the origin."""
        x1 = max(r.rect[2] for r in self.rooms)
        y1 = max(r.rect[3] for r in self.rooms)
        return (math.ceil(x1 / self.resolution - 1e-6), math.ceil(y1 / self.resolution - 1e-6))

    @cached_property
    def grid(self) -> np.ndarray:
        """``(nx, ny)`` bool occupancy of the move costs: True where the robot cannot be."""
        return self.occupied(self.inflation)

    def occupied(self, reach: float) -> np.ndarray:
        """``(nx, ny)`` bool: cells whose centre is not at least ``reach`` inside a room (or
        in the door's opening), or lies within ``reach`` of a footprint (in it, when 0)."""
        x, y = self._centres()
        return ~self._in_rooms(x, y, reach) | self._near_footprint(
            x, y, range(len(self.boxes)), reach
        )

    def _centres(self) -> tuple[np.ndarray, np.ndarray]:
        nx, ny = self.shape
        res = self.resolution
        return np.meshgrid((np.arange(nx) + 0.5) * res, (np.arange(ny) + 0.5) * res, indexing="ij")

    def _in_rooms(self, x: np.ndarray, y: np.ndarray, reach: float) -> np.ndarray:
        """Centres at least ``reach`` inside a room, or in the door's opening (strictly
        inside, when ``reach`` is 0)."""
        r = max(reach - _EPS, _EPS)
        inside = np.zeros(x.shape, dtype=bool)
        for room in self.rooms:
            x0, y0, x1, y1 = room.rect
            inside |= (x >= x0 + r) & (x <= x1 - r) & (y >= y0 + r) & (y <= y1 - r)
        (dx, dy0), (_, dy1) = self.door
        return inside | ((np.abs(x - dx) <= r) & (y >= dy0 + r) & (y <= dy1 - r))

    def _near_footprint(self, x: np.ndarray, y: np.ndarray, which, reach: float):
        """Cells whose centre lies within ``reach`` of a footprint of ``which`` (or on it);
        each footprint is tested on its bounding block of cells only."""
        near = np.zeros(x.shape, dtype=bool)
        res = self.resolution
        for c in which:
            x0, y0, x1, y1 = self.boxes[c]
            i0, j0 = max(0, int((x0 - reach) // res)), max(0, int((y0 - reach) // res))
            i1, j1 = int((x1 + reach) // res) + 1, int((y1 + reach) // res) + 1
            block = (slice(i0, i1), slice(j0, j1))
            d = _distance(self.boxes[c], x[block], y[block])
            near[block] |= (d < reach) | (d == 0)
        return near

    def cell(self, point: Point) -> tuple[int, int]:
        """The grid cell holding ``point``."""
        return (int(point[0] // self.resolution), int(point[1] // self.resolution))

    @cached_property
    def _graph(self) -> tuple[Any, np.ndarray]:
        """The free cells' graph (CSR, step lengths in cells) and flat cell -> node (-1)."""
        return self.free_graph(~self.grid)

    def free_graph(self, free: np.ndarray) -> tuple[Any, np.ndarray]:
        """The move graph over the ``free`` cells (module doc): CSR with step lengths in
        cells, and flat cell -> node (-1 where occupied)."""
        (wall, dy0), (_, dy1) = self.door
        return _free_graph(free, self.resolution, self.inflation == 0, (wall, dy0, dy1))

    @cached_property
    def _search(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dijkstra from every access point: ``(dist (P, n), pred (P, n), nodes (P,))``."""
        graph, node_of = self._graph
        ny = self.shape[1]
        nodes = []
        for p, point in enumerate(self.access):
            i, j = self.cell(point)
            n = node_of[i * ny + j] if 0 <= i < self.shape[0] and 0 <= j < ny else -1
            if n < 0:
                raise AntplanError(f"layout: the access point of {m.PLACES[p]} is not a free cell")
            nodes.append(n)
        nodes = np.array(nodes, dtype=np.int64)
        dist, pred = dijkstra(graph, directed=False, indices=nodes, return_predecessors=True)
        return dist, pred, nodes

    def lengths(self) -> np.ndarray:
        """``(P, P)`` shortest grid path lengths between access points, in cells."""
        dist, _, nodes = self._search
        out = dist[:, nodes]
        if not np.isfinite(out).all():
            a, b = (int(v[0]) for v in np.nonzero(~np.isfinite(out)))
            raise AntplanError(f"layout: no path from {m.PLACES[a]} to {m.PLACES[b]}")
        return out

    def path(self, a: int, b: int) -> list[Point]:
        """The shortest grid path from place ``a`` to place ``b`` as cell centres (metres)."""
        dist, pred, nodes = self._search
        if not np.isfinite(dist[a, nodes[b]]):
            raise AntplanError(f"layout: no path from {m.PLACES[a]} to {m.PLACES[b]}")
        _, node_of = self._graph
        cells = np.flatnonzero(node_of >= 0)
        chain, node = [], int(nodes[b])
        while node >= 0:
            chain.append(node)
            node = int(pred[a, node])
        ny, res = self.shape[1], self.resolution
        out = []
        for n in reversed(chain):
            i, j = divmod(int(cells[n]), ny)
            out.append((round((i + 0.5) * res, 6), round((j + 0.5) * res, 6)))
        return out

    # -- JSON -------------------------------------------------------------------------------
    def to_json(self) -> dict:
        return {
            "rooms": [{"name": r.name, "rect": list(r.rect)} for r in self.rooms],
            "door": [list(p) for p in self.door],
            "boxes": {name: list(b) for name, b in zip(m.CONTAINERS, self.boxes, strict=True)},
            "access": {name: list(p) for name, p in zip(m.PLACES, self.access, strict=True)},
            "resolution": self.resolution,
            "robot_radius": self.robot_radius,
            "inflation": self.inflation,
        }

    @classmethod
    def from_json(cls, data: Any, where: str = "layout") -> Layout:
        """Inverse of :meth:`to_json`, every part checked; errors name the field. A layout
        without ``inflation`` (written before the field existed) inflates by the radius."""
        f = Fields(data, where)
        known = ("rooms", "door", "boxes", "access", "resolution", "robot_radius", "inflation")
        no_other_fields(f, known)
        rooms = _rooms_from_json(f)
        door = _door_from_json(f, rooms)
        boxes = _named(f, "boxes", m.CONTAINERS, _rect)
        for c, box in enumerate(boxes):
            room = rooms[1 if c in m.TABLES else 0]
            if not _contains(room.rect, box):
                raise AntplanError(f"field '{where}.boxes.{m.CONTAINERS[c]}': not in {room.name}")
        access = _named(f, "access", m.PLACES, _point)
        for p, point in enumerate(access):
            room = rooms[1 if p in m.TABLES else 0]
            if not _contains(room.rect, (*point, *point)):
                raise AntplanError(f"field '{where}.access.{m.PLACES[p]}': not in {room.name}")
        res = _number(f, "resolution", RANGES["resolution"])
        radius = _number(f, "robot_radius", RANGES["robot_radius"])
        if radius < res:
            raise AntplanError(f"field '{where}.robot_radius': expected at least the resolution")
        inflation = _number(f, "inflation", (0.0, radius)) if "inflation" in f.data else radius
        layout = cls(rooms, door, boxes, access, res, radius, inflation)
        if layout.shape[0] * layout.shape[1] > MAX_CELLS:
            raise AntplanError(f"field '{where}.resolution': more than {MAX_CELLS:,} grid cells")
        stand = layout.occupied(radius)  # the robot stands clear there (so the cell is free)
        for p, point in enumerate(access):
            if stand[layout.cell(point)]:
                raise AntplanError(
                    f"field '{where}.access.{m.PLACES[p]}': not a free grid cell (the robot"
                    f" stands {radius:g} m clear of walls and footprints)"
                )
        return layout


def _distance(box: Rect, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Euclidean distance from every point to the rectangle (0 inside)."""
    dx = np.maximum(np.maximum(box[0] - x, 0.0), x - box[2])
    dy = np.maximum(np.maximum(box[1] - y, 0.0), y - box[3])
    return np.hypot(dx, dy)


def _free_graph(
    free: np.ndarray, res: float, touch_corners: bool, door: tuple[float, float, float]
) -> tuple[Any, np.ndarray]:
    """The 8-connected graph of the free cells: steps 1, diagonals sqrt 2 (where the 2 x 2
    block is free, unless ``touch_corners``), none crossing the wall line ``x = door[0]``
    outside the door's segment ``[door[1], door[2]]``."""
    nx, ny = free.shape
    flat = free.ravel()
    node_of = np.full(flat.size, -1, dtype=np.int64)
    node_of[flat] = np.arange(int(flat.sum()))
    idx = np.arange(flat.size).reshape(nx, ny)
    if touch_corners:
        up, down = free[:-1, :-1] & free[1:, 1:], free[1:, :-1] & free[:-1, 1:]
    else:
        up = down = free[:-1, :-1] & free[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
    pairs = [
        (idx[:-1, :][free[:-1, :] & free[1:, :]], ny, 1.0),
        (idx[:, :-1][free[:, :-1] & free[:, 1:]], 1, 1.0),
        (idx[:-1, :-1][up], ny + 1, math.sqrt(2)),
        (idx[1:, :-1][down], 1 - ny, math.sqrt(2)),
    ]
    src = np.concatenate([a for a, _, _ in pairs])
    dst = np.concatenate([a + step for a, step, _ in pairs])
    w = np.concatenate([np.full(a.size, wt) for a, _, wt in pairs])
    keep = ~_crosses_wall(src, dst, ny, res, door)
    n = int(flat.sum())
    edges = (w[keep], (node_of[src[keep]], node_of[dst[keep]]))
    return coo_matrix(edges, shape=(n, n)).tocsr(), node_of


def _crosses_wall(
    src: np.ndarray, dst: np.ndarray, ny: int, res: float, door: tuple[float, float, float]
) -> np.ndarray:
    """Whether each step between flat cells meets the line ``x = wall`` outside the door."""
    wall, y0, y1 = door
    i, k = src // ny, dst // ny
    c = wall / res - 0.5  # the line in column units: cell i's centre is at column i
    out = np.zeros(src.size, dtype=bool)
    at = np.flatnonzero((np.minimum(i, k) <= c + _EPS) & (c - _EPS <= np.maximum(i, k)))
    if at.size:
        px, qx = (i[at] + 0.5) * res, (k[at] + 0.5) * res
        py, qy = (src[at] % ny + 0.5) * res, (dst[at] % ny + 0.5) * res
        dx = np.where(qx != px, qx - px, 1.0)
        y = np.where(qx != px, py + (wall - px) / dx * (qy - py), py)
        out[at] = (y < y0 - _EPS) | (y > y1 + _EPS)
    return out


# -- generation -----------------------------------------------------------------------------
def make_layout(cfg: RestaurantConfig, rng: np.random.Generator) -> Layout:
    """A floor plan drawn from ``rng``; an attempt that fails a check is redrawn from the same
    stream (deterministic); after :data:`MAX_ATTEMPTS` the error says why."""
    return draw_layout(cfg, rng)[0]


def draw_layout(cfg: RestaurantConfig, rng: np.random.Generator) -> tuple[Layout, int]:
    """:func:`make_layout`'s plan and the number of attempts it took. An antplan-v1 attempt
    redraws everything; a followup one keeps the rooms for :data:`FURNISH_TRIES` attempts
    (so a hard-to-furnish room is not traded for a larger one, which would bias the areas)."""
    rooms_of, tries = (
        (_rooms_v1, 1) if cfg.world == "antplan-v1" else (_rooms_followup, FURNISH_TRIES)
    )
    last, plan = "no attempt", None
    for k in range(MAX_ATTEMPTS):
        try:
            if plan is None or k % tries == 0:
                plan = None
                plan = rooms_of(cfg, rng)
            return _furnish(cfg, rng, *plan), k + 1
        except _Retry as exc:
            last = str(exc)
    raise AntplanError(
        f"no valid restaurant floor plan in {MAX_ATTEMPTS} attempts ({last}); the rooms may be"
        " too small for the containers and clearances configured"
    )


def _snap(value: float, res: float) -> float:
    return round(round(value / res) * res, 6)


def _uniform(rng: np.random.Generator, bounds: tuple[float, float], res: float) -> float:
    return _snap(float(rng.uniform(bounds[0], bounds[1])), res)


def quantile(knots: tuple[float, ...], u: float) -> float:
    """The quantile function of evenly spaced ``knots`` at ``u`` in [0, 1] (linear)."""
    return float(np.interp(u, np.linspace(0.0, 1.0, len(knots)), knots))


def _rooms_v1(cfg: RestaurantConfig, rng: np.random.Generator):
    """The antplan-v1 rooms and door, in a fixed order (then :func:`_furnish`)."""
    res = cfg.resolution
    kw, kh = _uniform(rng, cfg.kitchen_width, res), _uniform(rng, cfg.kitchen_height, res)
    sw = _uniform(rng, cfg.serving_width, res)
    sh = min(_uniform(rng, cfg.serving_height, res), kh)
    sy = _snap(float(rng.uniform(0.0, kh - sh)), res)
    serving = (kw, sy, round(kw + sw, 6), round(sy + sh, 6))
    rooms = (Room("kitchen", (0.0, 0.0, kw, kh)), Room("servingroom", serving))
    dw = _uniform(rng, cfg.door_width, res)
    margin = cfg.door_margin()
    if sh < dw + 2 * margin:
        raise _Retry("the door does not fit the shared wall")
    dy = _snap(float(rng.uniform(sy + margin, sy + sh - margin - dw)), res)
    door = ((kw, dy), (kw, round(dy + dw, 6)))
    c = cfg.clearance
    keep_out = (kw - 2 * c, dy - c, kw + 2 * c, dy + dw + c)  # the door's approach stays free
    return rooms, door, lambda box: not _overlaps(box, keep_out, 0.0)


def _rooms_followup(cfg: RestaurantConfig, rng: np.random.Generator):
    """The followup rooms and door, in a fixed order: the two areas (a Gaussian copula), the
    rooms' shapes, the serving room's place along the wall, the door (centred)."""
    res, margin = cfg.resolution, cfg.door_margin()
    z0, z1 = rng.standard_normal(2)
    rho = cfg.area_correlation
    u_s = _phi(rho * z0 + math.sqrt(max(0.0, 1.0 - rho * rho)) * z1)
    area_k, area_s = quantile(cfg.kitchen_area, _phi(z0)), quantile(cfg.serving_area, u_s)
    along_k, along_s = (
        quantile(k, float(rng.random())) for k in (cfg.kitchen_aspect, cfg.serving_aspect)
    )
    kh = max(res, _snap(math.sqrt(area_k * along_k), res))
    kw = max(res, _snap(area_k / kh, res))
    dw = _uniform(rng, cfg.door_width, res)
    sh = _snap(min(max(math.sqrt(area_s * along_s), dw + 2 * margin), kh), res)
    sw = max(res, _snap(area_s / sh, res))
    sy = _snap(float(rng.uniform(0.0, kh - sh)), res)
    if sh < dw + 2 * margin - _EPS:
        raise _Retry("the door does not fit the shared wall")
    serving = (kw, sy, round(kw + sw, 6), round(sy + sh, 6))
    rooms = (Room("kitchen", (0.0, 0.0, kw, kh)), Room("servingroom", serving))
    dy = _snap(sy + (sh - dw) / 2, res)
    door = ((kw, dy), (kw, round(dy + dw, 6)))
    segment = (kw, dy, kw, dy + dw)
    return rooms, door, lambda box: _gap(box, segment) >= cfg.door_clearance - _EPS


def _phi(z: float) -> float:
    """The standard normal distribution function."""
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


def _gap(a: Rect, b: Rect) -> float:
    """Euclidean distance between two axis-aligned rectangles (0 when they meet)."""
    dx = max(0.0, a[0] - b[2], b[0] - a[2])
    dy = max(0.0, a[1] - b[3], b[1] - a[3])
    return math.hypot(dx, dy)


def _furnish(cfg, rng, rooms, door, door_ok) -> Layout:
    """The footprints (each passing ``door_ok``), access points and start of a plan."""
    res = cfg.resolution
    inflation = cfg.robot_radius if cfg.world == "antplan-v1" else cfg.path_inflation
    boxes: list[Rect] = []
    for c in range(m.N_CONTAINERS):
        room = rooms[1 if c in m.TABLES else 0]
        boxes.append(_footprint(cfg, rng, room.rect, boxes, door_ok))
    draft = Layout(rooms, door, tuple(boxes), (), res, cfg.robot_radius, inflation)
    access, start = _access_points(draft, rng, cfg.clearance, cfg.world != "antplan-v1")
    return Layout(rooms, door, tuple(boxes), (*access, start), res, cfg.robot_radius, inflation)


def _footprint(cfg, rng, room: Rect, taken: list[Rect], door_ok) -> Rect:
    """A footprint against a random wall of ``room``, clear of ``taken`` and the door. In the
    followup world it stands free in the room instead with probability ``free_standing``,
    and either kind falls back on the other when it does not fit."""
    res, gap = cfg.resolution, cfg.wall_gap
    x0, y0, x1, y1 = room
    followup = cfg.world != "antplan-v1"
    free_first = followup and bool(rng.random() < cfg.free_standing)
    for k in range(2 * FOOTPRINT_TRIES if followup else FOOTPRINT_TRIES):
        standing = followup and (k < FOOTPRINT_TRIES) == free_first
        wall = 4 if standing else int(rng.integers(4))  # 4: standing free
        w = max(res, _uniform(rng, cfg.container_size, res))
        h = max(res, _uniform(rng, cfg.container_size, res))
        if w + 2 * gap > x1 - x0 or h + 2 * gap > y1 - y0:
            continue
        if wall < 2:  # west or east: slide along y
            bx = x0 + gap if wall == 0 else x1 - gap - w
            by = _snap(float(rng.uniform(y0 + gap, y1 - gap - h)), res)
            by = min(max(by, y0 + gap), y1 - gap - h)
        elif wall < 4:  # south or north: slide along x
            by = y0 + gap if wall == 2 else y1 - gap - h
            bx = _snap(float(rng.uniform(x0 + gap, x1 - gap - w)), res)
            bx = min(max(bx, x0 + gap), x1 - gap - w)
        else:  # standing free
            bx = min(max(_uniform(rng, (x0 + gap, x1 - gap - w), res), x0 + gap), x1 - gap - w)
            by = min(max(_uniform(rng, (y0 + gap, y1 - gap - h), res), y0 + gap), y1 - gap - h)
        box = (round(bx, 6), round(by, 6), round(bx + w, 6), round(by + h, 6))
        if door_ok(box) and not any(_overlaps(box, other, cfg.clearance) for other in taken):
            return box
    raise _Retry("could not fit every container footprint with the clearance")


def _overlaps(a: Rect, b: Rect, margin: float) -> bool:
    return (
        a[0] < b[2] + margin
        and b[0] < a[2] + margin
        and a[1] < b[3] + margin
        and b[1] < a[3] + margin
    )


def _access_points(
    draft: Layout, rng: np.random.Generator, clearance: float, seek: bool
) -> tuple[list[Point], Point]:
    """Each container's access cell (where the robot stands ``robot_radius`` clear, in its
    room and the largest component of the move graph, next to the footprint, closest to its
    centre) and a uniformly drawn such kitchen cell for the start; any two at least
    ``max(clearance / 2, 1.5 cells)`` apart (else the attempt is redrawn). With ``seek`` (the
    followup world), cells too near an earlier access point are passed over, and the search
    widens up to :data:`ACCESS_REACH` from the footprint when no cell is near."""
    free = ~draft.grid
    graph, node_of = draft.free_graph(free)
    _, labels = connected_components(graph, directed=False)
    main = np.zeros(free.size, dtype=bool)
    main[node_of >= 0] = labels == np.bincount(labels).argmax()
    main = main.reshape(free.shape)
    if draft.inflation != draft.robot_radius:
        main &= ~draft.occupied(draft.robot_radius)
    x, y = draft._centres()
    res = draft.resolution
    separation = max(clearance / 2, 1.5 * res)
    rooms = [main & (x > r[0]) & (x < r[2]) & (y > r[1]) & (y < r[3]) for r in (
        room.rect for room in draft.rooms)]  # fmt: skip
    points: list[Point] = []
    for c, box in enumerate(draft.boxes):
        room = rooms[1 if c in m.TABLES else 0]
        reach = draft.robot_radius + 1.5 * res
        ring = np.flatnonzero(room & draft._near_footprint(x, y, [c], reach))
        while seek and not ring.size and reach < ACCESS_REACH:
            reach += res
            ring = np.flatnonzero(room & draft._near_footprint(x, y, [c], reach))
        if not ring.size:
            raise _Retry(f"{m.CONTAINERS[c]} has no reachable access point")
        cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
        d = np.hypot(x.ravel()[ring] - cx, y.ravel()[ring] - cy)
        point = _centre(int(ring[np.argmin(d)]), free.shape[1], res)
        if any(math.dist(point, q) < separation for q in points):
            raise _Retry("two access points are too close")
        points.append(point)
        if seek:  # later containers pass over the cells too near this point
            for r in rooms:
                r &= np.hypot(x - point[0], y - point[1]) >= separation
    kitchen = draft.rooms[0].rect
    ok = main & (x < kitchen[2]) & (y < kitchen[3])
    for q in points:
        ok &= np.hypot(x - q[0], y - q[1]) >= separation
    cands = np.flatnonzero(ok.ravel())
    if cands.size == 0:
        raise _Retry("no free kitchen cell for the start pose")
    start = _centre(int(cands[int(rng.integers(cands.size))]), free.shape[1], res)
    return points, start


def _centre(flat: int, ny: int, res: float) -> Point:
    i, j = divmod(flat, ny)
    return (round((i + 0.5) * res, 6), round((j + 0.5) * res, 6))


# -- move costs -----------------------------------------------------------------------------
def move_costs(layout: Layout, cost_scale: float) -> np.ndarray:
    """``(P, P)`` int64 move costs: ``round(length * cost_scale)`` (length in cells, at least
    1 between distinct places), then closed under the triangle inequality."""
    raw = np.rint(layout.lengths() * cost_scale).astype(np.int64)
    raw = np.maximum(raw, 1)
    np.fill_diagonal(raw, 0)
    return metric_closure(raw)


def metric_closure(cost: np.ndarray) -> np.ndarray:
    """Floyd-Warshall: ``cost[a, c] <= cost[a, b] + cost[b, c]`` for every ``b``."""
    out = cost.copy()
    for k in range(out.shape[0]):
        out = np.minimum(out, out[:, k : k + 1] + out[k : k + 1, :])
    return out


# -- JSON readers ---------------------------------------------------------------------------
def no_other_fields(f: Fields, known: tuple[str, ...]) -> None:
    """Refuse a field of ``f`` not in ``known`` (a misspelt field is not silently ignored)."""
    extra = [k for k in f.data if k not in known]
    if extra:
        raise AntplanError(f"field '{f._name(extra[0])}': unknown (known: {', '.join(known)})")


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= MAX_COORD


def _rect(value: Any, name: str) -> Rect:
    ok = isinstance(value, list) and len(value) == 4 and all(_finite(v) for v in value)
    if not ok or not (value[0] < value[2] and value[1] < value[3]):
        raise AntplanError(
            f"field '{name}': expected [x0, y0, x1, y1] with 0 <= x0 < x1, 0 <= y0 < y1 <= 1000"
        )
    return tuple(float(v) for v in value)


def _point(value: Any, name: str) -> Point:
    if not (isinstance(value, list) and len(value) == 2 and all(_finite(v) for v in value)):
        raise AntplanError(f"field '{name}': expected [x, y] with 0 <= x, y <= 1000")
    return (float(value[0]), float(value[1]))


def _number(f: Fields, key: str, bounds: tuple[float, float]) -> float:
    v = f.get(key, (int, float))
    if not bounds[0] <= v <= bounds[1]:
        raise AntplanError(
            f"field '{f._name(key)}': expected a value in [{bounds[0]:g}, {bounds[1]:g}], got {v}"
        )
    return float(v)


def _named(f: Fields, key: str, names: tuple[str, ...], read) -> tuple:
    section = f.sub(key)
    if set(section.data) != set(names):
        raise AntplanError(f"field '{section.where}': expected exactly {', '.join(names)}")
    return tuple(read(section.data[n], section._name(n)) for n in names)


def _rooms_from_json(f: Fields) -> tuple[Room, ...]:
    items = f.get("rooms", list)
    names = [Fields(r, f"{f.where}.rooms[{i}]").get("name", str) for i, r in enumerate(items)]
    if names != list(ROOMS):
        raise AntplanError(f"field '{f.where}.rooms': expected the rooms {', '.join(ROOMS)}")
    rooms = tuple(
        Room(n, _rect(Fields(r, "").get("rect", list), f"{f.where}.rooms[{i}].rect"))
        for i, (n, r) in enumerate(zip(names, items, strict=True))
    )
    if abs(rooms[0].rect[2] - rooms[1].rect[0]) > _EPS:
        raise AntplanError(
            f"field '{f.where}.rooms': the serving room must adjoin the kitchen's east wall"
        )
    return rooms


def _door_from_json(f: Fields, rooms: tuple[Room, ...]) -> tuple[Point, Point]:
    name = f"{f.where}.door"
    v = f.get("door", list)
    if len(v) != 2:
        raise AntplanError(f"field '{name}': expected two end points [[x, y0], [x, y1]]")
    a, b = _point(v[0], f"{name}[0]"), _point(v[1], f"{name}[1]")
    wall = rooms[0].rect[2]
    low = max(rooms[0].rect[1], rooms[1].rect[1])
    high = min(rooms[0].rect[3], rooms[1].rect[3])
    if abs(a[0] - wall) > _EPS or abs(b[0] - wall) > _EPS or not low <= a[1] < b[1] <= high:
        raise AntplanError(f"field '{name}': expected a segment of the shared wall x = {wall:g}")
    return a, b


def _contains(outer: Rect, inner: Rect) -> bool:
    return (
        outer[0] - _EPS <= inner[0]
        and outer[1] - _EPS <= inner[1]
        and inner[2] <= outer[2] + _EPS
        and inner[3] <= outer[3] + _EPS
    )
