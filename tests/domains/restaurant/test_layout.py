"""Restaurant floor plans: geometry, the occupancy grid, access points and move costs, checked
against a plain-Python occupancy test and Dijkstra written here from the module's definition."""

import heapq
import itertools
import json
import math

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.layout import Layout, make_layout, metric_closure, move_costs

SEEDS = range(25)


@pytest.fixture(scope="module")
def envs():
    return [generate(seed) for seed in SEEDS]


def _free(layout, i, j):
    """Whether cell (i, j) is free, straight from the definition (one cell at a time)."""
    res, r = layout.resolution, layout.robot_radius
    x, y = (i + 0.5) * res, (j + 0.5) * res
    inside = any(
        x0 + r <= x + 1e-9 and x <= x1 - r + 1e-9 and y0 + r <= y + 1e-9 and y <= y1 - r + 1e-9
        for x0, y0, x1, y1 in (room.rect for room in layout.rooms)
    )
    (dx, dy0), (_, dy1) = layout.door
    inside = inside or (abs(x - dx) <= r and dy0 + r <= y + 1e-9 and y <= dy1 - r + 1e-9)
    if not inside:
        return False
    for x0, y0, x1, y1 in layout.boxes:
        d = math.hypot(max(x0 - x, 0, x - x1), max(y0 - y, 0, y - y1))
        if d < r or d == 0:
            return False
    return True


def _dijkstra(free, source):
    """Shortest 8-connected path lengths (in cells) from ``source``; a diagonal step needs
    both cells beside it free."""
    nx, ny = free.shape
    dist = {source: 0.0}
    heap = [(0.0, source)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[(i, j)]:
            continue
        for di, dj in itertools.product((-1, 0, 1), repeat=2):
            a, b = i + di, j + dj
            if (di, dj) == (0, 0) or not (0 <= a < nx and 0 <= b < ny) or not free[a, b]:
                continue
            if di and dj and not (free[a, j] and free[i, b]):
                continue
            nd = d + (math.sqrt(2) if di and dj else 1.0)
            if nd < dist.get((a, b), math.inf):
                dist[(a, b)] = nd
                heapq.heappush(heap, (nd, (a, b)))
    return dist


def _cell(layout, p):
    return (int(p[0] // layout.resolution), int(p[1] // layout.resolution))


def test_rooms_are_side_by_side_with_a_door_on_the_shared_wall(envs):
    cfg = RestaurantConfig()
    for env in envs:
        kitchen, serving = env.layout.rooms
        assert (kitchen.name, serving.name) == ("kitchen", "servingroom")
        k, s = kitchen.rect, serving.rect
        assert k[:2] == (0.0, 0.0) and s[0] == k[2]
        assert cfg.kitchen_width[0] - 0.05 <= k[2] <= cfg.kitchen_width[1] + 0.05
        assert cfg.serving_width[0] - 0.05 <= s[2] - s[0] <= cfg.serving_width[1] + 0.05
        assert 8.5 <= s[2] <= 11.5 and 7.0 <= k[3] <= 9.0  # "about 10 x 8 m"
        assert k[1] <= s[1] and s[3] <= k[3]
        (ax, ay), (bx, by) = env.layout.door
        assert ax == bx == k[2] and s[1] < ay < by < s[3]
        assert cfg.door_width[0] - 0.05 <= by - ay <= cfg.door_width[1] + 0.05


def test_footprints_stand_near_walls_apart_and_in_their_rooms(envs):
    cfg = RestaurantConfig()
    for env in envs:
        boxes = env.layout.boxes
        assert len(boxes) == m.N_CONTAINERS
        for c, (x0, y0, x1, y1) in enumerate(boxes):
            room = env.layout.rooms[1 if c in m.TABLES else 0].rect
            assert room[0] < x0 < x1 < room[2] and room[1] < y0 < y1 < room[3]
            for side in (x1 - x0, y1 - y0):
                assert cfg.container_size[0] - 0.05 <= side <= cfg.container_size[1] + 0.05
            gaps = (x0 - room[0], room[2] - x1, y0 - room[1], room[3] - y1)
            assert min(gaps) == pytest.approx(cfg.wall_gap, abs=1e-6)
        for a, b in itertools.combinations(boxes, 2):
            apart = max(b[0] - a[2], a[0] - b[2], b[1] - a[3], a[1] - b[3])
            assert apart >= cfg.clearance - 1e-9


def test_occupancy_grid_matches_the_definition():
    layout = generate(4).layout
    grid = layout.grid
    nx, ny = grid.shape
    want = np.array([[not _free(layout, i, j) for j in range(ny)] for i in range(nx)])
    assert np.array_equal(grid, want)
    assert (~grid).sum() > 0.5 * grid.size  # mostly free floor


def test_access_points_are_free_reachable_and_next_to_their_footprint(envs):
    for env in envs:
        layout = env.layout
        free = ~layout.grid
        assert len(layout.access) == m.N_PLACES == len(set(layout.access))
        reach = _dijkstra(free, _cell(layout, layout.access[m.START]))
        for p, point in enumerate(layout.access):
            cell = _cell(layout, point)
            assert free[cell] and cell in reach, m.PLACES[p]
            assert env.room_of(p) == (1 if p in m.TABLES else 0)
            room = layout.rooms[env.room_of(p)].rect
            assert room[0] < point[0] < room[2] and room[1] < point[1] < room[3]
            if p < m.N_CONTAINERS:
                x0, y0, x1, y1 = layout.boxes[p]
                d = math.hypot(
                    max(x0 - point[0], 0, point[0] - x1), max(y0 - point[1], 0, point[1] - y1)
                )
                assert layout.robot_radius <= d < layout.robot_radius + 1.5 * layout.resolution


@pytest.mark.parametrize("seed", [0, 7, 13])
def test_move_costs_equal_an_independent_dijkstra(seed):
    env = generate(seed)
    layout = env.layout
    free = ~layout.grid
    cells = [_cell(layout, p) for p in layout.access]
    n = m.N_PLACES
    raw = [[0] * n for _ in range(n)]
    for a in range(n):
        dist = _dijkstra(free, cells[a])
        for b in range(n):
            if a != b:
                raw[a][b] = max(1, round(dist[cells[b]] * env.config.cost_scale))
                assert len(layout.path(a, b)) >= 2
                steps = np.diff(np.array(layout.path(a, b)), axis=0)
                assert np.hypot(steps[:, 0], steps[:, 1]).sum() / layout.resolution == (
                    pytest.approx(dist[cells[b]])
                )
    for k in range(n):  # Floyd-Warshall, plainly
        for a in range(n):
            for b in range(n):
                raw[a][b] = min(raw[a][b], raw[a][k] + raw[k][b])
    assert env.move_cost.tolist() == raw


def test_paths_walk_free_cells_between_the_access_points():
    layout = generate(2).layout
    free = ~layout.grid
    for a, b in [(0, 12), (m.START, 10), (5, 3)]:
        path = layout.path(a, b)
        assert path[0] == layout.access[a] and path[-1] == layout.access[b]
        for p, q in itertools.pairwise(path):
            assert free[_cell(layout, p)] and free[_cell(layout, q)]
            assert max(abs(p[0] - q[0]), abs(p[1] - q[1])) == pytest.approx(layout.resolution)


def test_move_costs_are_metric_on_many_seeds(envs):
    for env in envs:
        c = env.move_cost
        assert c.dtype == np.int64 and c.shape == (m.N_PLACES, m.N_PLACES)
        assert (c == c.T).all() and not c.diagonal().any()
        assert (c[~np.eye(m.N_PLACES, dtype=bool)] >= 1).all()
        assert (c[:, :, None] <= c[:, None, :] + c.T[None, :, :]).all()  # c[a,b] <= c[a,k]+c[k,b]
        # a move between rooms goes through the door: never shorter than the straight line
        cross = np.hypot(*np.subtract(env.layout.access[0], env.layout.access[10]))
        assert c[0, 10] >= cross / env.layout.resolution - 1


def test_cost_scale_multiplies_the_raw_lengths():
    base = generate(1)
    scaled = generate(1, RestaurantConfig(cost_scale=3.0))
    lengths = base.layout.lengths()
    raw = np.maximum(np.rint(lengths * 3.0), 1).astype(np.int64)
    np.fill_diagonal(raw, 0)
    assert np.array_equal(scaled.move_cost, metric_closure(raw))
    assert (scaled.move_cost >= 2 * base.move_cost).all()


def test_layouts_are_deterministic_and_seeded():
    cfg = RestaurantConfig()

    def draw(seed):
        return make_layout(cfg, np.random.default_rng(seed)).to_json()

    assert json.dumps(draw(5)) == json.dumps(draw(5))
    assert draw(5) != draw(6)


def test_layout_json_round_trips_and_paths_survive():
    layout = generate(8).layout
    back = Layout.from_json(json.loads(json.dumps(layout.to_json())))
    assert back == layout and back.to_json() == layout.to_json()
    assert back.path(0, 11) == layout.path(0, 11)
    assert np.array_equal(move_costs(back, 1.0), generate(8).move_cost)


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.pop("door"), "door"),
        (lambda d: d["rooms"].reverse(), "layout.rooms"),
        (lambda d: d["rooms"][1]["rect"].__setitem__(0, 1.0), "layout.rooms"),
        (lambda d: d["door"][0].__setitem__(0, 0.5), "layout.door"),
        (lambda d: d["boxes"].pop("fountain"), "layout.boxes"),
        (lambda d: d["boxes"]["fountain"].__setitem__(2, -1), "layout.boxes.fountain"),
        (lambda d: d["boxes"].__setitem__("servingtable1", [0.1, 0.1, 0.5, 0.5]), "servingtable1"),
        (lambda d: d["access"].__setitem__("start", [1, "x"]), "layout.access.start"),
        (lambda d: d.__setitem__("resolution", 7), "layout.resolution"),
        (lambda d: d.__setitem__("robot_radius", True), "layout.robot_radius"),
    ],
)
def test_malformed_layouts_name_the_field(edit, field):
    data = json.loads(json.dumps(generate(0).layout.to_json()))
    edit(data)
    with pytest.raises(AntplanError, match=field) as err:
        Layout.from_json(data)
    assert "\n" not in str(err.value)


def test_a_plan_too_small_for_its_containers_fails_after_bounded_attempts():
    cfg = RestaurantConfig(
        kitchen_width=(2.0, 2.0), kitchen_height=(2.5, 2.5), serving_height=(2.5, 2.5)
    )
    with pytest.raises(AntplanError, match="no valid restaurant floor plan in 50 attempts"):
        make_layout(cfg, np.random.default_rng(0))
