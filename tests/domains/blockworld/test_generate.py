"""Invariants of 50 generated environments (issue 2, done-when (a))."""

import json

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains.blockworld import Env, Task, WorldConfig, generate
from antplan.domains.blockworld.config import EXTRA_COLOURS
from antplan.domains.blockworld.motion import segments_hit_rects
from antplan.domains.blockworld.world import START
from antplan.planning.simulate import validate

SEEDS = range(50)


@pytest.fixture(scope="module")
def fifty():
    return [generate(s) for s in SEEDS]


def test_layout(fifty):
    cfg = WorldConfig()
    for env in fifty:
        colours = [r.colour for r in env.regions]
        assert colours[:2] == ["red", "blue"] and colours.count("white") == 1
        assert set(colours) <= {"red", "blue", "white", *EXTRA_COLOURS}
        assert len(set(colours)) == len(colours)
        rects = [r.rect for r in env.regions] + list(env.obstacles)
        for i, (x0, y0, x1, y1) in enumerate(rects):
            assert 0 <= x0 < x1 <= cfg.size and 0 <= y0 < y1 <= cfg.size
            for a0, b0, a1, b1 in rects[i + 1 :]:  # pairwise disjoint
                assert x1 <= a0 or a1 <= x0 or y1 <= b0 or b1 <= y0
        for r_index, region in enumerate(env.regions):
            lo, hi = cfg.white_locations if region.colour == "white" else cfg.locations_per_region
            assert lo <= len(region.locations) <= hi
            for li in region.locations:
                loc = env.locations[li]
                assert loc.region == r_index
                x0, y0, x1, y1 = region.rect
                assert x0 < loc.xy[0] < x1 and y0 < loc.xy[1] < y1
        assert sorted(i for r in env.regions for i in r.locations) == list(range(env.n_locations))
        assert cfg.obstacles[0] <= len(env.obstacles) <= cfg.obstacles[1]


def test_blocks_and_initial_state(fifty):
    cfg = WorldConfig()
    for env in fifty:
        names = [b.name for b in env.blocks]
        assert names == [chr(ord("A") + i) for i in range(len(names))]
        n_white = sum(b.colour == "white" for b in env.blocks)
        assert cfg.white_blocks[0] <= n_white <= cfg.white_blocks[1]
        region_colours = {r.colour for r in env.regions}
        assert {b.colour for b in env.blocks} <= region_colours
        free = env.n_locations - len(env.blocks)
        assert cfg.free_locations[0] <= free <= cfg.free_locations[1]
        s = env.initial_state
        assert s.robot == env.start_place and s.held == -1
        assert all(0 <= loc < env.n_locations for loc in s.blocks)
        assert len(set(s.blocks)) == len(s.blocks)  # one block per location
        env.check_state(s)


def test_move_costs_are_a_metric_from_the_roadmap(fifty):
    for env in fifty:
        m = env.move_cost
        n = env.n_locations + 1
        assert m.shape == (n, n) and m.dtype == np.int64
        assert (m == m.T).all() and not m.diagonal().any()
        assert (m[~np.eye(n, dtype=bool)] > 0).all()  # every place reachable, none coincide
        assert not (m[:, None, :] > m[:, :, None] + m[None, :, :]).any()  # triangle inequality
        xy = np.array([loc.xy for loc in env.locations] + [env.start])
        euclid = np.linalg.norm(xy[:, None] - xy[None], axis=2) * env.config.cost_scale
        # A path through the free space is never shorter than the straight line (rounding aside) ...
        assert (m >= np.floor(euclid) - n / 2).all()
        # ... and equals it (rounded) when the straight line misses every inflated obstacle.
        rects = np.array(env.obstacles, dtype=float).reshape(-1, 4)
        rects = rects + np.array([-1, -1, 1, 1]) * env.config.robot_radius
        i, j = np.triu_indices(n, 1)
        clear = ~segments_hit_rects(xy[i], xy[j], rects)
        assert (m[i[clear], j[clear]] <= np.rint(euclid[i[clear], j[clear]])).all()
        if len(env.obstacles) == 0:
            assert clear.all()


def test_task_distribution(fifty, greedy):
    for env in fifty:
        assert 20 <= len(env.tasks) <= 25
        tasks = [t for t, _ in env.tasks]
        assert len(set(tasks)) == len(tasks)
        probs = np.array([p for _, p in env.tasks])
        assert probs.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.allclose(probs, probs[0])
        for task in tasks:
            assert 1 <= len(task.directives) <= 2
            for b, r in task.directives:
                assert env.blocks[env.block(b)].colour != "white"
                assert env.regions[env.region(r)].colour != "white"
            env.check_task(task)
            assert Task.parse(str(task)) == task
            # Achievable: a constructed plan reaches the goal in the simulator.
            actions, _ = greedy(env, env.initial_state, task)
            validate(env, env.initial_state, actions, task.goal())


def test_tasks_achievable_from_random_states(fifty, greedy, rng):
    for env in fifty[:10]:
        for _ in range(5):
            state = env.random_state(rng)
            for task, _ in env.tasks:
                actions, _ = greedy(env, state, task)
                validate(env, state, actions, task.goal())


def test_deterministic_bytes(fifty):
    for env in fifty[:20]:
        again = generate(env.seed)
        assert json.dumps(again.to_json()) == json.dumps(env.to_json())
    assert json.dumps(generate(1).to_json()) != json.dumps(generate(2).to_json())


def test_json_round_trip_exact(fifty, rng):
    for env in fifty:
        text = json.dumps(env.to_json())
        back = Env.from_json(json.loads(text))
        assert json.dumps(back.to_json()) == text
        assert (back.move_cost == env.move_cost).all()
        assert back.initial_state == env.initial_state
        assert back.tasks == env.tasks
        for _ in range(3):
            state = env.random_state(rng, robot=int(rng.integers(env.n_locations + 1)))
            assert env.state_from_json(json.loads(json.dumps(env.state_to_json(state)))) == state
        for task, _ in env.tasks:
            assert Task.from_json(json.loads(json.dumps(task.to_json()))) == task


def test_held_state_round_trip(env):
    s = env.initial_state
    loc = s.blocks[0]
    held, _ = env.apply(
        env.apply(s, ("move", START, env.place_names[loc]))[0],
        (
            "pick",
            env.blocks[0].name,
            env.place_names[loc],
            env.regions[env.locations[loc].region].name,
        ),
    )
    data = json.loads(json.dumps(env.state_to_json(held)))
    assert data["holding"] == env.blocks[0].name and data["blocks"][env.blocks[0].name] is None
    assert env.state_from_json(data) == held


def test_config_changes_generation():
    cfg = WorldConfig(obstacles=(0, 0), locations_per_region=(3, 3))
    env = generate(3, cfg)
    assert not env.obstacles
    assert all(len(r.locations) == 3 for r in env.regions if r.colour != "white")
    assert WorldConfig.from_json(cfg.to_json()) == cfg


@pytest.mark.parametrize(
    "data, field",
    [
        ({"size": "big"}, "size"),
        ({"obstacles": [0, "a"]}, "obstacles"),
        ({"tasks": 5}, "tasks"),
        ({"nope": 1}, "nope"),
        ({"colour_match": 2.0}, "colour_match"),
    ],
)
def test_bad_config_names_the_field(data, field):
    with pytest.raises(AntplanError, match=field):
        WorldConfig.from_json(data)
