"""The Gymnasium interface: registration, check_env for every domain and mode, seeding,
ground actions against the simulator, the flat wrapper, and that only antplan.gym imports
gymnasium."""

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import antplan.gym as ag
from antplan.core.errors import AntplanError
from antplan.core.types import InvalidAction
from antplan.domains import domain_names, get_domain
from markers import requires_native

pytestmark = requires_native
MODES = [(m, p) for m in ("decision", "primitive") for p in (False, True)]


def test_every_domain_is_registered():
    ids = [ag.env_id(d) for d in domain_names()]
    assert "antplan/Blockworld-v0" in ids
    assert all(i in gymnasium.registry for i in ids)


@pytest.mark.parametrize("domain", domain_names())
@pytest.mark.parametrize("mode,prepare", MODES)
def test_check_env(domain, mode, prepare):
    env = gymnasium.make(
        ag.env_id(domain), mode=mode, prepare=prepare, length=3, render_mode="rgb_array"
    )
    check_env(env.unwrapped, skip_render_check=False)
    check_env(ag.FlatObservation(env))
    image = env.render()
    assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8


def _rollout(env, seed, policy_seed):
    policy = ag.RandomPolicy(policy_seed)
    obs, info = env.reset(seed=seed)
    trace = [(info["env_seed"], info["sequence"], obs["action_mask"].tobytes())]
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(env, obs))
        trace.append((reward, obs["graph"].nodes.tobytes(), obs["task"].tobytes()))
        done = terminated or truncated
    return trace


@pytest.mark.parametrize("mode,prepare", MODES)
def test_reset_seed_reproduces_the_episode(mode, prepare):
    a = ag.AntplanEnv(mode=mode, prepare=prepare, length=4)
    b = ag.AntplanEnv(mode=mode, prepare=prepare, length=4)
    assert _rollout(a, 7, 1) == _rollout(b, 7, 1)
    assert _rollout(a, 7, 1) != _rollout(a, 8, 1)


def test_seed_ranges_follow_the_cli_splits():
    assert ag.seed_range("train") == (0, 10_000)
    assert ag.seed_range("test") == (10_000, 20_000)
    assert ag.seed_range("evaluation") == (20_000, 20_032)
    assert ag.seed_range("5:9") == (5, 9)
    env = ag.AntplanEnv(seeds="test", length=2)
    for s in range(5):
        assert 10_000 <= env.reset(seed=s)[1]["env_seed"] < 20_000
    with pytest.raises(AntplanError, match="env_seed"):
        env.reset(options={"env_seed": 3})
    with pytest.raises(AntplanError, match="seeds"):
        ag.AntplanEnv(seeds="nine")


@pytest.mark.parametrize("domain", domain_names())
def test_applicable_actions_are_exactly_those_the_simulator_accepts(domain):
    dom = get_domain(domain)
    rng = np.random.default_rng(0)
    for seed in (0, 1):
        world = dom.generate(seed)
        ground = world.ground_actions()
        assert len(set(ground)) == len(ground)
        state = world.random_state(rng)
        for _ in range(60):  # a random walk: holding, at start, at locations
            ok = []
            for action in ground:
                try:
                    world.apply(state, action)
                    ok.append(action)
                except InvalidAction:
                    pass
            assert [tuple(a) for a in world.applicable_actions(state)] == ok
            state = world.apply(state, ok[int(rng.integers(len(ok)))])[0]


def test_decision_candidates_are_ap_candidates_and_costs_are_planned():
    env = ag.AntplanEnv(length=5, candidate_costs=True, seeds="evaluation")
    obs, info = env.reset(seed=2)
    planner = env.planner
    while True:
        world, state, task = env.world, env.state, env.task
        result = planner.solve(world, state, task.goal())
        assert info["next_myopic_cost"] == result.cost
        n = int(obs["action_mask"].sum())
        assert n == len(env.candidates) and env.candidates[0] == env._myopic.end
        costs = [planner.solve(world, state, world.state_goal(c)).cost for c in env.candidates]
        assert costs[0] <= result.cost  # the myopic end state is reached at the myopic cost
        assert obs["candidate_costs"][1:n].tolist() == costs[1:]
        a = n - 1
        obs, reward, terminated, _, info = env.step(a)
        assert reward == -(result.cost if a == 0 else costs[a])
        assert info["myopic_cost"] == result.cost and info["chosen"] == a
        assert world.satisfies(env.state, task.goal())
        if terminated:
            break


def test_invalid_action_is_a_noop_and_truncates():
    env = ag.AntplanEnv(length=2, max_task_steps=3)
    obs, _ = env.reset(seed=0)
    bad = int(np.flatnonzero(obs["action_mask"] == 0)[0])
    state = env.state
    for i in range(3):
        obs, reward, terminated, truncated, info = env.step(bad)
        assert info["invalid_action"] and reward == 0 and env.state == state
        assert truncated == (i == 2) and not terminated


def test_flat_observation_is_fixed_size_and_errors_name_the_option():
    env = ag.FlatObservation(ag.AntplanEnv(mode="primitive", length=2))
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and obs.dtype == np.float32
    small = ag.FlatObservation(ag.AntplanEnv(length=2), max_nodes=4)
    with pytest.raises(AntplanError, match="max_nodes"):
        small.reset(seed=0)


def test_options_are_checked():
    with pytest.raises(AntplanError, match="mode"):
        ag.AntplanEnv(mode="fly")
    with pytest.raises(AntplanError, match="max_actions"):
        ag.AntplanEnv(mode="primitive", max_actions=10)


def test_antplan_and_its_cli_do_not_import_gymnasium():
    code = (
        "import sys, antplan, antplan.cli, antplan.experiments.evaluate, antplan.commands.evaluate;"
        "assert 'gymnasium' not in sys.modules, 'gymnasium imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
