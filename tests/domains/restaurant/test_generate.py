"""Generation of restaurant environments: determinism, JSON round trips, the configuration
and its two worlds, files written before the followup world existed, and the Domain object."""

import hashlib
import json
import time

import numpy as np
import pytest

from antplan.core.domain import Domain
from antplan.core.errors import AntplanError
from antplan.domains import env_from_json, get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.tasks import task_distribution
from antplan.domains.restaurant.world import Env

V1 = RestaurantConfig(world="antplan-v1")
WORLDS = {"followup": RestaurantConfig(), "antplan-v1": V1}


def _bytes(env):
    return json.dumps(env.to_json()).encode()


@pytest.mark.parametrize("world", list(WORLDS))
def test_same_seed_same_bytes_different_seeds_differ(world):
    cfg = WORLDS[world]
    texts = [_bytes(generate(s, cfg)) for s in range(6)]
    assert [_bytes(generate(s, cfg)) for s in range(6)] == texts
    assert len(set(texts)) == 6
    initial = {generate(s, cfg).initial_state for s in range(6)}
    assert len(initial) == 6


def test_the_worlds_differ_and_keep_the_initial_state_stream():
    for seed in range(4):
        new, old = generate(seed), generate(seed, V1)
        assert new.layout != old.layout and _bytes(new) != _bytes(old)
        assert new.initial_state == old.initial_state  # its own stream, as before


@pytest.mark.parametrize("world", list(WORLDS))
def test_env_json_round_trips_byte_for_byte(world):
    for seed in (0, 9, 10_001):
        env = generate(seed, WORLDS[world])
        data = json.loads(_bytes(env))
        assert data["schema"] == "antplan.restaurant.env" and data["version"] == 1
        assert _bytes(Env.from_json(data)) == _bytes(env)
        back = env_from_json(json.loads(_bytes(env)))  # the registry recognises the schema
        assert back.domain == "restaurant" and _bytes(back) == _bytes(env)
        assert np.array_equal(back.move_cost, env.move_cost)


def test_generated_envs_are_complete():
    env = generate(4)
    env.check_state(env.initial_state)
    assert env.tasks == task_distribution()
    for task, _ in env.tasks:
        env.check_task(task)
    assert env.move_cost.shape == (m.N_PLACES, m.N_PLACES)
    assert env.layout.resolution == RestaurantConfig().resolution


def test_generation_is_fast():
    t0 = time.perf_counter()
    for seed in range(10):
        generate(100 + seed)
    assert (time.perf_counter() - t0) / 10 < 0.5  # ~20 ms measured


# sha256 (first 16 hex digits) of generate(seed).to_json() as json.dumps wrote it at commit
# 2fdf7fd, before the followup world: the antplan-v1 world must still write these files.
V1_FILES = {0: "487931cfbd4142ad", 25: "f02b4b16e908db49", 50: "173b813be079efaf",
            75: "a64b2260fb8a3aa9", 100: "2e96fe3b4cb18741", 125: "c70714306b94177f",
            150: "fee8afb42dabad84", 175: "635902dbb2b33a37"}  # fmt: skip


def _as_before(env) -> dict:
    """``env``'s JSON without the two fields the followup world added."""
    data = env.to_json()
    assert data["config"].pop("world") == "antplan-v1"
    assert data["layout"].pop("inflation") == data["layout"]["robot_radius"]
    return data


def test_antplan_v1_is_the_world_of_before_and_its_old_files_read():
    for seed, digest in V1_FILES.items():
        env = generate(seed, V1)
        old = _as_before(env)
        assert hashlib.sha256(json.dumps(old).encode()).hexdigest()[:16] == digest, seed
        back = Env.from_json(old)  # a file written before the followup world
        assert back.config == V1 and back.layout.inflation == V1.robot_radius
        assert _bytes(back) == _bytes(env)
        assert np.array_equal(back.move_cost, env.move_cost)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3", 2**63])
def test_bad_seeds_are_refused(seed):
    with pytest.raises(AntplanError, match="seed"):
        generate(seed)


@pytest.mark.parametrize("world", list(WORLDS))
def test_config_round_trips_and_changes_the_world(world):
    cfg = RestaurantConfig(world=world, container_size=(0.6, 0.8), cost_scale=2.0, p_dirty=0.0)
    assert RestaurantConfig.from_json(json.loads(json.dumps(cfg.to_json()))) == cfg
    env = generate(3, cfg)
    assert env.config == cfg and env.initial_state.dirty == 0
    assert _bytes(env) != _bytes(generate(3, WORLDS[world]))
    assert Env.from_json(json.loads(_bytes(env))).config == cfg


def test_configs_name_their_world():
    assert RestaurantConfig.from_json({}) == RestaurantConfig() == WORLDS["followup"]
    assert RestaurantConfig.from_json({"world": "antplan-v1"}) == V1
    assert RestaurantConfig.from_json({"world": "followup", "p_dirty": 0.25}).p_dirty == 0.25
    # without "world", a field only antplan-v1 has names it (every config written before)
    assert RestaurantConfig.from_json({"kitchen_width": [5.5, 6.5]}) == V1
    assert list(V1.to_json())[0] == "world" and "kitchen_area" not in V1.to_json()
    assert "kitchen_width" not in RestaurantConfig().to_json()
    assert RestaurantConfig(world="antplan-v1").kitchen_area is None
    with pytest.raises(AntplanError, match="'kitchen_width': not a field of world 'followup'"):
        RestaurantConfig(kitchen_width=(5.0, 6.0))


@pytest.mark.parametrize(
    ("data", "why"),
    [
        ([], "config: expected a JSON object"),
        ({"size": 3}, "unknown field 'size'"),
        ({"p_dirty": 1.5}, "config field 'p_dirty': expected a value in"),
        ({"p_dirty": "half"}, "field 'config.p_dirty': expected int or float"),
        ({"max_objects": 2.5}, "config field 'max_objects': expected an integer"),
        ({"kitchen_width": [7, 6]}, "config field 'kitchen_width': expected .low, high."),
        ({"kitchen_width": [6]}, "config field 'kitchen_width': expected .low, high."),
        ({"kitchen_width": 6}, "field 'config.kitchen_width': expected list"),
        ({"resolution": 0.02, "kitchen_width": [50, 50]}, "grid cells"),
        ({"robot_radius": 0.05}, "config field 'robot_radius': expected at least"),
        ({"world": "antplan-v1", "door_width": [1, 6]}, "config field 'door_width'"),
        ({"cost_scale": 0}, "config field 'cost_scale'"),
        ({"world": "v2"}, "config field 'world': expected one of followup, antplan-v1"),
        ({"world": 1}, "field 'config.world': expected str"),
        ({"world": "followup", "kitchen_width": [5, 6]}, "unknown field 'kitchen_width' for world"),
        ({"world": "antplan-v1", "kitchen_area": [20, 40]}, "unknown field 'kitchen_area'"),
        ({"kitchen_area": [30, 20]}, "'kitchen_area': expected 2 to 101 non-decreasing knots"),
        ({"kitchen_area": [30]}, "'kitchen_area': expected 2 to 101 numbers"),
        ({"serving_area": [10, 3000]}, "'serving_area': expected 2 to 101 non-decreasing"),
        ({"kitchen_aspect": [1, "2"]}, "'kitchen_aspect': expected 2 to 101 numbers"),
        ({"area_correlation": 1.5}, "config field 'area_correlation': expected a value in"),
        ({"path_inflation": 0.3}, "'path_inflation': expected at most robot_radius"),
        ({"free_standing": 1.5}, "config field 'free_standing': expected a value in .0, 1."),
        ({"world": "antplan-v1", "free_standing": 0.5}, "unknown field 'free_standing'"),
        ({"kitchen_area": [2000, 2500], "resolution": 0.02}, "grid cells"),
    ],
)
def test_bad_configs_are_one_line_errors_naming_the_field(data, why):
    with pytest.raises(AntplanError, match=why) as err:
        RestaurantConfig.from_json(data)
    assert "\n" not in str(err.value)


def test_the_domain_object():
    domain = get_domain("restaurant")
    assert isinstance(domain, Domain) and domain.name == "restaurant"
    assert domain.default_config() == RestaurantConfig()
    env = domain.generate(7)
    assert _bytes(env) == _bytes(generate(7))
    assert _bytes(domain.env_from_json(json.loads(_bytes(env)))) == _bytes(env)
    task = domain.parse_task("serve-coffee mug2 servingtable3")
    assert domain.task_from_json(task.to_json()) == task
    with pytest.raises(AntplanError, match="expected a JSON object"):
        domain.task_from_json("clean mug1")
    specs = domain.planners()
    assert specs["native"].module == "antplan.domains.restaurant.planners.native"
    assert specs["native"].cls == "NativePlanner"
    assert specs["python"].module == "antplan.domains.restaurant.planners.reference"
    assert specs["python"].cls == "ReferencePlanner"
