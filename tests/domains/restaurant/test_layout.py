"""Restaurant floor plans in both worlds: geometry, the occupancy grid, access points and move
costs, checked against a plain-Python occupancy test and Dijkstra written here from the
module's definition; the followup world's areas, door and uninflated paths."""

import heapq
import itertools
import json
import math

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import WORLDS, RestaurantConfig
from antplan.domains.restaurant.generate import floor_plan, generate
from antplan.domains.restaurant.layout import (
    ACCESS_REACH,
    Layout,
    Room,
    make_layout,
    metric_closure,
    move_costs,
    quantile,
)

SEEDS = range(25)
V1 = RestaurantConfig(world="antplan-v1")
FOLLOWUP = RestaurantConfig(world="followup")
CONFIGS = {"antplan-v1": V1, "followup": FOLLOWUP}


@pytest.fixture(scope="module")
def envs():
    """antplan-v1 environments (the old world's figures are pinned under its name)."""
    return [generate(seed, V1) for seed in SEEDS]


@pytest.fixture(scope="module")
def followup_envs():
    return [generate(seed, FOLLOWUP) for seed in SEEDS]


@pytest.fixture(scope="module", params=list(CONFIGS))
def world_envs(request, envs, followup_envs):
    """The environments of each world in turn."""
    return envs if request.param == "antplan-v1" else followup_envs


def _free(layout, i, j):
    """Whether cell (i, j) is free, straight from the definition (one cell at a time):
    centre at least ``inflation`` inside a room (strictly inside for 0) or in the door's
    opening, and farther than ``inflation`` from every footprint (outside it for 0)."""
    res, r = layout.resolution, layout.inflation
    x, y = (i + 0.5) * res, (j + 0.5) * res
    (dx, dy0), (_, dy1) = layout.door
    if r == 0:
        inside = any(x0 < x < x1 and y0 < y < y1 for x0, y0, x1, y1 in _rects(layout))
        inside = inside or (abs(x - dx) < 1e-9 and dy0 < y < dy1)
    else:
        inside = any(
            x0 + r <= x + 1e-9 and x <= x1 - r + 1e-9 and y0 + r <= y + 1e-9 and y <= y1 - r + 1e-9
            for x0, y0, x1, y1 in _rects(layout)
        )
        inside = inside or (abs(x - dx) <= r and dy0 + r <= y + 1e-9 and y <= dy1 - r + 1e-9)
    if not inside:
        return False
    for x0, y0, x1, y1 in layout.boxes:
        d = math.hypot(max(x0 - x, 0, x - x1), max(y0 - y, 0, y - y1))
        if d < r or d == 0:
            return False
    return True


def _rects(layout):
    return [room.rect for room in layout.rooms]


def _through_wall(layout, i, j, a, b):
    """Whether the step between the centres of cells (i, j) and (a, b) crosses the shared
    wall's line outside the door (walls lie on cell boundaries in generated plans)."""
    res = layout.resolution
    (wall, dy0), (_, dy1) = layout.door
    px, qx = (i + 0.5) * res, (a + 0.5) * res
    if not (min(px, qx) < wall < max(px, qx)):
        return False
    y = ((j + 0.5) * res + (b + 0.5) * res) / 2  # the wall is halfway between the centres
    return not (dy0 - 1e-9 <= y <= dy1 + 1e-9)


def _dijkstra(layout, free, source):
    """Shortest 8-connected path lengths (in cells) from ``source``: a diagonal step needs
    both cells beside it free unless the grid is uninflated (a point may touch a corner);
    no step crosses the shared wall outside the door."""
    nx, ny = free.shape
    dist = {source: 0.0}
    heap = [(0.0, source)]
    point = layout.inflation == 0
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[(i, j)]:
            continue
        for di, dj in itertools.product((-1, 0, 1), repeat=2):
            a, b = i + di, j + dj
            if (di, dj) == (0, 0) or not (0 <= a < nx and 0 <= b < ny) or not free[a, b]:
                continue
            if di and dj and not point and not (free[a, j] and free[i, b]):
                continue
            if _through_wall(layout, i, j, a, b):
                continue
            nd = d + (math.sqrt(2) if di and dj else 1.0)
            if nd < dist.get((a, b), math.inf):
                dist[(a, b)] = nd
                heapq.heappush(heap, (nd, (a, b)))
    return dist


def _cell(layout, p):
    return (int(p[0] // layout.resolution), int(p[1] // layout.resolution))


def test_rooms_are_side_by_side_with_a_door_on_the_shared_wall(envs):
    cfg = V1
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
    cfg = V1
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


def test_followup_rooms_door_and_footprints(followup_envs):
    cfg = FOLLOWUP
    free_standing = 0
    for env in followup_envs:
        (k, s), ((dx, dy0), (_, dy1)) = (r.rect for r in env.layout.rooms), env.layout.door
        assert k[:2] == (0.0, 0.0) and s[0] == k[2] == dx and k[1] <= s[1] and s[3] <= k[3]
        assert dy1 - dy0 == pytest.approx(2.0)  # the follow-up's 2 m door,
        assert (dy0 + dy1) / 2 == pytest.approx((s[1] + s[3]) / 2, abs=0.051)  # centred
        assert s[3] - s[1] >= 2.0 + 2 * cfg.door_margin() - 1e-9
        door = (dx, dy0, dx, dy1)
        boxes = env.layout.boxes
        for c, box in enumerate(boxes):
            room = s if c in m.TABLES else k
            gaps = (box[0] - room[0], room[2] - box[2], box[1] - room[1], room[3] - box[3])
            assert min(gaps) >= cfg.wall_gap - 1e-9
            free_standing += min(gaps) > cfg.wall_gap + 1e-9
            gap_x = max(0.0, door[0] - box[2], box[0] - door[2])
            gap_y = max(0.0, door[1] - box[3], box[1] - door[3])
            assert math.hypot(gap_x, gap_y) >= cfg.door_clearance - 1e-9  # the door buffer
        for a, b in itertools.combinations(boxes, 2):
            assert max(b[0] - a[2], a[0] - b[2], b[1] - a[3], a[1] - b[3]) >= cfg.clearance - 1e-9
    share = free_standing / (len(followup_envs) * m.N_CONTAINERS)
    assert 0.25 < share < 0.5  # free_standing is 0.38 (a fallback of either kind adds some)


def test_followup_areas_follow_the_stated_quantiles():
    """Over 200 seeds the rooms' areas fall where the knots put them: the medians near the
    knots' medians, the deciles within a few square metres, nothing outside the range (the
    rooms' sides are snapped to 0.1 m, so areas move by up to about half a square metre)."""
    cfg = FOLLOWUP
    areas = {"kitchen": [], "serving": []}
    for seed in range(200):
        rooms = floor_plan(seed, cfg)[0].rooms
        for name, room in zip(areas, rooms, strict=True):
            x0, y0, x1, y1 = room.rect
            areas[name].append((x1 - x0) * (y1 - y0))
    for name, knots in (("kitchen", cfg.kitchen_area), ("serving", cfg.serving_area)):
        a = np.array(areas[name])
        assert knots[0] - 1.0 <= a.min() and a.max() <= knots[-1] + 1.0, name
        assert abs(np.median(a) - quantile(knots, 0.5)) < 2.5, name
        for q in (0.1, 0.25, 0.75, 0.9):
            assert abs(np.quantile(a, q) - quantile(knots, q)) < 4.0, (name, q)
    rank = np.corrcoef(
        np.argsort(np.argsort(areas["kitchen"])), np.argsort(np.argsort(areas["serving"]))
    )
    assert 0.1 < rank[0, 1] < 0.5  # the copula's correlation (0.26 stated) shows


def test_the_default_world_is_the_followup():
    assert RestaurantConfig() == FOLLOWUP and generate(3).config == FOLLOWUP
    assert set(WORLDS) == {"followup", "antplan-v1"}
    assert generate(3).layout.inflation == 0.0 and generate(3, V1).layout.inflation == 0.2


@pytest.mark.parametrize(("world", "seed"), [("antplan-v1", 4), ("followup", 4), ("followup", 9)])
def test_occupancy_grid_matches_the_definition(world, seed):
    layout = generate(seed, CONFIGS[world]).layout
    grid = layout.grid
    nx, ny = grid.shape
    want = np.array([[not _free(layout, i, j) for j in range(ny)] for i in range(nx)])
    assert np.array_equal(grid, want)
    assert (~grid).sum() > 0.5 * grid.size  # mostly free floor


def test_access_points_are_free_reachable_and_next_to_their_footprint(world_envs):
    widened = 0
    for env in world_envs:
        layout = env.layout
        free = ~layout.grid
        stand = ~layout.occupied(layout.robot_radius)
        assert len(layout.access) == m.N_PLACES == len(set(layout.access))
        reach = _dijkstra(layout, free, _cell(layout, layout.access[m.START]))
        for p, point in enumerate(layout.access):
            cell = _cell(layout, point)
            assert free[cell] and stand[cell] and cell in reach, m.PLACES[p]
            assert env.room_of(p) == (1 if p in m.TABLES else 0)
            room = layout.rooms[env.room_of(p)].rect
            assert room[0] < point[0] < room[2] and room[1] < point[1] < room[3]
            if p < m.N_CONTAINERS:
                x0, y0, x1, y1 = layout.boxes[p]
                d = math.hypot(
                    max(x0 - point[0], 0, point[0] - x1), max(y0 - point[1], 0, point[1] - y1)
                )
                near = layout.robot_radius + 1.5 * layout.resolution
                assert layout.robot_radius <= d < (near if layout.inflation else ACCESS_REACH)
                widened += d >= near
    assert widened <= 0.01 * len(world_envs) * m.N_CONTAINERS  # the followup's rare far ones


@pytest.mark.parametrize("world", list(CONFIGS))
@pytest.mark.parametrize("seed", [0, 7, 13])
def test_move_costs_equal_an_independent_dijkstra(world, seed):
    env = generate(seed, CONFIGS[world])
    layout = env.layout
    free = ~layout.grid
    cells = [_cell(layout, p) for p in layout.access]
    n = m.N_PLACES
    raw = [[0] * n for _ in range(n)]
    for a in range(n):
        dist = _dijkstra(layout, free, cells[a])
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


@pytest.mark.parametrize("world", list(CONFIGS))
def test_paths_walk_free_cells_between_the_access_points(world):
    layout = generate(2, CONFIGS[world]).layout
    free = ~layout.grid
    (wall, dy0), (_, dy1) = layout.door
    for a, b in [(0, 12), (m.START, 10), (5, 3)]:
        path = layout.path(a, b)
        assert path[0] == layout.access[a] and path[-1] == layout.access[b]
        crossings = 0
        for p, q in itertools.pairwise(path):
            assert free[_cell(layout, p)] and free[_cell(layout, q)]
            assert max(abs(p[0] - q[0]), abs(p[1] - q[1])) == pytest.approx(layout.resolution)
            if min(p[0], q[0]) < wall < max(p[0], q[0]):  # through the door only
                crossings += 1
                assert dy0 - 1e-9 <= (p[1] + q[1]) / 2 <= dy1 + 1e-9
        assert crossings == (1 if (a in m.TABLES) != (b in m.TABLES) else 0)


def _one_box(inflation: float) -> Layout:
    """Two rooms, one footprint (2.0-3.0 x 1.0-2.0) between two access points at its
    mid-height: the path must go round it."""
    rooms = (Room("kitchen", (0.0, 0.0, 5.0, 4.0)), Room("servingroom", (5.0, 0.0, 7.0, 4.0)))
    door = ((5.0, 1.0), (5.0, 3.0))
    access = ((1.55, 1.55), (3.45, 1.55))
    return Layout(rooms, door, ((2.0, 1.0, 3.0, 2.0),), access, 0.1, 0.2, inflation)


def test_an_uninflated_path_hugs_the_footprint():
    """Cells (15, 15) to (34, 15) round cells 20-29 x 10-19: five diagonals to (20, 20), the
    first touching the footprint's corner, nine steps along its edge, five diagonals down:
    10 sqrt 2 + 9 cells. Inflated by the robot's radius (the antplan-v1 grid) the path keeps
    0.2 m off the footprint and cannot touch corners, so it is longer."""
    exact = _one_box(0.0)
    assert exact.lengths()[0, 1] == pytest.approx(10 * math.sqrt(2) + 9)
    assert exact.path(0, 1)[5] == (2.05, 2.05)  # the cell diagonal to the corner cell
    inflated = _one_box(0.2)  # cells nearer than 0.2 m occupied: it climbs to row 22 and back
    assert inflated.lengths()[0, 1] >= 14 * math.sqrt(2) + 5 - 1e-9
    free = ~inflated.grid
    dist = _dijkstra(inflated, free, (15, 15))
    assert inflated.lengths()[0, 1] == pytest.approx(dist[(34, 15)])


def test_the_uninflated_grid_keeps_the_wall_between_the_rooms():
    """Both columns beside the shared wall are free floor in the uninflated grid, so the wall is
    a rule on steps: from cell (49, 3) to the cell across the wall, (50, 3), the path climbs to
    the door (its jamb at y = 1.0 may be touched, as a footprint's corner): 7 steps up to row
    10, a diagonal through (5.0, 1.0), 6 steps down: 13 + sqrt 2 cells."""
    base = _one_box(0.0)
    assert not base.grid[49, 3] and not base.grid[50, 3]
    layout = Layout(base.rooms, base.door, base.boxes, ((4.95, 0.35), (5.05, 0.35)), 0.1, 0.2, 0.0)
    assert layout.lengths()[0, 1] == pytest.approx(13 + math.sqrt(2))
    assert _dijkstra(layout, ~layout.grid, (49, 3))[(50, 3)] == pytest.approx(13 + math.sqrt(2))
    path = layout.path(0, 1)
    assert max(y for _, y in path) == pytest.approx(1.05)


def test_move_costs_are_metric_on_many_seeds(world_envs):
    for env in world_envs:
        c = env.move_cost
        assert c.dtype == np.int64 and c.shape == (m.N_PLACES, m.N_PLACES)
        assert (c == c.T).all() and not c.diagonal().any()
        assert (c[~np.eye(m.N_PLACES, dtype=bool)] >= 1).all()
        assert (c[:, :, None] <= c[:, None, :] + c.T[None, :, :]).all()  # c[a,b] <= c[a,k]+c[k,b]
        # a move between rooms goes through the door: never shorter than the straight line
        cross = np.hypot(*np.subtract(env.layout.access[0], env.layout.access[10]))
        assert c[0, 10] >= cross / env.layout.resolution - 1


@pytest.mark.parametrize("world", list(CONFIGS))
def test_cost_scale_multiplies_the_raw_lengths(world):
    base = generate(1, CONFIGS[world])
    scaled = generate(1, RestaurantConfig(world=world, cost_scale=3.0))
    lengths = base.layout.lengths()
    raw = np.maximum(np.rint(lengths * 3.0), 1).astype(np.int64)
    np.fill_diagonal(raw, 0)
    assert np.array_equal(scaled.move_cost, metric_closure(raw))
    assert (scaled.move_cost >= 2 * base.move_cost).all()


@pytest.mark.parametrize("world", list(CONFIGS))
def test_layouts_are_deterministic_and_seeded(world):
    cfg = CONFIGS[world]

    def draw(seed):
        return make_layout(cfg, np.random.default_rng(seed)).to_json()

    assert json.dumps(draw(5)) == json.dumps(draw(5))
    assert draw(5) != draw(6)


@pytest.mark.parametrize("world", list(CONFIGS))
def test_layout_json_round_trips_and_paths_survive(world):
    layout = generate(8, CONFIGS[world]).layout
    back = Layout.from_json(json.loads(json.dumps(layout.to_json())))
    assert back == layout and back.to_json() == layout.to_json()
    assert back.path(0, 11) == layout.path(0, 11)
    assert np.array_equal(move_costs(back, 1.0), generate(8, CONFIGS[world]).move_cost)


def test_a_layout_written_before_inflation_existed_inflates_by_the_radius():
    layout = generate(8, V1).layout
    data = layout.to_json()
    assert data.pop("inflation") == 0.2
    assert Layout.from_json(data) == layout
    data = generate(8).layout.to_json()
    data.pop("inflation")  # the same plan read the old way is the inflated grid
    assert Layout.from_json(data).inflation == data["robot_radius"]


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
        (lambda d: d.__setitem__("inflation", 0.3), "layout.inflation"),
        (lambda d: d.__setitem__("inflation", "none"), "layout.inflation"),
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
        world="antplan-v1",
        kitchen_width=(2.0, 2.0),
        kitchen_height=(2.5, 2.5),
        serving_height=(2.5, 2.5),
    )
    with pytest.raises(AntplanError, match="no valid restaurant floor plan in 50 attempts"):
        make_layout(cfg, np.random.default_rng(0))
    small = RestaurantConfig(kitchen_area=(6.0, 6.0), serving_area=(6.0, 6.0))
    with pytest.raises(AntplanError, match="no valid restaurant floor plan in 50 attempts"):
        make_layout(small, np.random.default_rng(0))
