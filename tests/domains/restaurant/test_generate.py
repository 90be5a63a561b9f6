"""Generation of restaurant environments: determinism, JSON round trips, the configuration,
and the Domain object."""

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


def _bytes(env):
    return json.dumps(env.to_json()).encode()


def test_same_seed_same_bytes_different_seeds_differ():
    texts = [_bytes(generate(s)) for s in range(6)]
    assert [_bytes(generate(s)) for s in range(6)] == texts
    assert len(set(texts)) == 6
    initial = {generate(s).initial_state for s in range(6)}
    assert len(initial) == 6


def test_env_json_round_trips_byte_for_byte():
    for seed in (0, 9, 10_001):
        env = generate(seed)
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


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3", 2**63])
def test_bad_seeds_are_refused(seed):
    with pytest.raises(AntplanError, match="seed"):
        generate(seed)


def test_config_round_trips_and_changes_the_world():
    cfg = RestaurantConfig(container_size=(0.6, 0.8), cost_scale=2.0, p_dirty=0.0)
    assert RestaurantConfig.from_json(json.loads(json.dumps(cfg.to_json()))) == cfg
    assert RestaurantConfig.from_json({}) == RestaurantConfig()
    env = generate(3, cfg)
    assert env.config == cfg and env.initial_state.dirty == 0
    assert _bytes(env) != _bytes(generate(3))
    assert Env.from_json(json.loads(_bytes(env))).config == cfg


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
        ({"door_width": [1, 6]}, "config field 'door_width'"),
        ({"cost_scale": 0}, "config field 'cost_scale'"),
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
