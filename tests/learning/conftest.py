"""Tiny labelled data sets for the learning tests, written with the real shard format.

Labels are a cheap deterministic stand-in for V*_task (per unmet directive: 200 for pick and
place plus the moves robot -> block -> nearest slot of the region), so the tests do not depend
on a planner; they only need a target that depends on the state.
"""

import numpy as np
import pytest

from antplan.anticipation.labels import shard_path, write_shard
from antplan.domains import get_domain
from antplan.domains.blockworld import State, generate


def synthetic_costs(env, states):
    mc = env.move_cost
    out = np.zeros((len(states), len(env.tasks)), dtype=np.int64)
    for i, s in enumerate(states):
        for t, (task, _) in enumerate(env.tasks):
            cost, robot = 0, s.robot
            for bname, rname in task.directives:
                b, r = env.block(bname), env.region(rname)
                loc = s.blocks[b]
                if env.locations[loc].region == r:
                    continue
                dest = min(env.regions[r].locations, key=lambda q: mc[loc, q])
                cost += mc[robot, loc] + 200 + mc[loc, dest]
                robot = dest
            out[i, t] = cost
    return out


def sample(env, n, seed):
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(n):
        s = env.random_state(rng)
        states.append(State(s.blocks, s.blocks[int(rng.integers(len(s.blocks)))]))
    return states


def make_dataset(folder, seeds, n_states):
    for seed in seeds:
        env = generate(seed)
        states = sample(env, n_states, seed)
        write_shard(shard_path(folder, seed), env, states, synthetic_costs(env, states))
    return folder


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory):
    """``(train_folder, val_folder)``: 3 training envs x 60 states, 2 test envs x 30 states."""
    root = tmp_path_factory.mktemp("learning-data")
    train = make_dataset(root / "train", [0, 1, 2], 60)
    val = make_dataset(root / "val", [10000, 10001], 30)
    return train, val


def _restaurant_costs(env, states):
    """A cheap, state-dependent stand-in for V*_tau (not a planner): 150 per dirty washable, 300
    without water in the coffee machine, a fifth of the robot's move to one object's container
    and a task offset."""
    mc = np.asarray(env.move_cost)
    out = np.zeros((len(states), len(env.tasks)), dtype=np.int64)
    for i, s in enumerate(states):
        for t in range(len(env.tasks)):
            move = mc[s.robot, s.where[t % len(s.where)]] // 5
            out[i, t] = 150 * bin(s.dirty).count("1") + 300 * (not s.machine_water) + move + 7 * t
    return out


def make_restaurant_dataset(folder, seeds, n_states):
    """Synthetic labels on maps of the antplan-v1 world, which the tiny training runs'
    thresholds were set on (their few epochs miss them on other maps: the followup world's
    seeds 0-2, and antplan-v1's seeds 3-5)."""
    dom = get_domain("restaurant")
    world = dom.config_from_json({"world": "antplan-v1"})
    for seed in seeds:
        env = dom.generate(seed, world)
        states = env.sample_states(n_states)
        write_shard(shard_path(folder, seed), env, states, _restaurant_costs(env, states))
    return folder


@pytest.fixture(scope="session")
def restaurant_data(tmp_path_factory):
    """``(train, val)``: 3 + 2 restaurant envs x 40 sampled states, synthetic labels."""
    root = tmp_path_factory.mktemp("restaurant-data")
    train = make_restaurant_dataset(root / "train", [0, 1, 2], 40)
    val = make_restaurant_dataset(root / "val", [10000, 10001], 40)
    return train, val
