"""Every registered domain through the :class:`~antplan.core.domain.Domain` protocol.

Only the protocol is used (the registry, ``Env`` methods, the planner registry, capability
dispatch and the simulator), so a new domain is checked by registering it: generation and JSON,
tasks, planning and replay, exact-state goals, Alg. 1 candidates, waypoints, shards, graphs and
pictures.
"""

import json

import numpy as np
import pytest

from antplan.anticipation.labels import read_shard, write_shard
from antplan.core.domain import Domain, Env, GraphEncoder, Panel
from antplan.core.io import shard_path
from antplan.domains import domain_names, env_from_json, get_domain
from antplan.planning.base import cost_matrix
from antplan.planning.registry import default_planner_name, get_planner, planner_specs
from antplan.planning.simulate import simulate, validate

SEEDS = (0, 10001)
N_STATES = 3
N_TASKS = 4


@pytest.fixture(scope="module", params=domain_names())
def world(request):
    """``(name, domain, envs, states)``: two envs of the domain and a few states of the first."""
    domain = get_domain(request.param)
    envs = [domain.generate(seed) for seed in SEEDS]
    states = [envs[0].initial_state, *envs[0].sample_states(N_STATES - 1)]
    return request.param, domain, envs, states


@pytest.fixture(scope="module")
def plans(world):
    """The default backend's plans of the first tasks from each state: ``[(state, task, plan)]``."""
    name, _, envs, states = world
    planner = get_planner(default_planner_name(name), domain=name)
    env = envs[0]
    out = []
    for state in states:
        for task, _ in env.tasks[:N_TASKS]:
            result = planner.solve(env, state, task.goal())
            assert result.solved, (str(task), result.stats)
            out.append((state, task, result))
    return out


def test_the_domain_and_its_envs_follow_the_protocol(world):
    name, domain, envs, _ = world
    assert isinstance(domain, Domain) and domain.name == name
    assert isinstance(domain.graph, GraphEncoder)
    for env in envs:
        assert isinstance(env, Env) and env.domain == name
        assert isinstance(env.describe(), str) and "\n" not in env.describe()


def test_generation_is_deterministic_and_json_round_trips(world):
    _, domain, envs, _ = world
    for seed, env in zip(SEEDS, envs, strict=True):
        text = json.dumps(env.to_json())
        assert json.dumps(domain.generate(seed).to_json()) == text
        assert json.dumps(domain.env_from_json(json.loads(text)).to_json()) == text
        assert json.dumps(env_from_json(json.loads(text)).to_json()) == text
    assert envs[0].to_json() != envs[1].to_json()
    config = domain.default_config()
    assert domain.config_from_json(json.loads(json.dumps(config.to_json()))) == config
    assert domain.generate(SEEDS[0], config).to_json() == envs[0].to_json()


def test_states_are_valid_and_round_trip(world):
    _, _, envs, states = world
    env = envs[0]
    rng = np.random.default_rng(0)
    more = [env.random_state(rng) for _ in range(3)]
    assert env.sample_states(N_STATES - 1) == states[1:]  # state i depends on (seed, i) only
    assert env.sample_states(1) == states[1:2]
    for state in states + more:
        env.check_state(state)
        back = env.state_from_json(json.loads(json.dumps(env.state_to_json(state))))
        assert back == state and hash(back) == hash(state)


def test_task_distribution(world):
    _, domain, envs, _ = world
    for env in envs:
        tasks = [t for t, _ in env.tasks]
        probs = np.array([p for _, p in env.tasks])
        assert len(tasks) == len(set(tasks)) > 0
        assert (probs > 0).all() and probs.sum() == pytest.approx(1.0, abs=1e-9)
        for task in tasks:
            env.check_task(task)
            assert domain.parse_task(str(task)) == task
            assert domain.task_from_json(json.loads(json.dumps(task.to_json()))) == task


def test_default_backend_plans_replay_in_the_simulator(world, plans):
    _, _, envs, _ = world
    env = envs[0]
    for state, task, result in plans:
        trace = validate(env, state, result.actions, task.goal())
        assert trace.cost == result.cost
        assert env.satisfies(trace.end, task.goal())


def test_every_exact_backend_gives_the_same_costs(world, plans):
    name, _, envs, states = world
    env = envs[0]
    goals = [task.goal() for task, _ in env.tasks[:N_TASKS]]
    want = np.array([r.cost for _, _, r in plans], dtype=np.int64).reshape(len(states), -1)
    backends = [b for b in planner_specs(name) if b != "fd"]
    for backend in backends:
        # the pure-Python reference (seconds per restaurant problem) on the first two tasks;
        # tests/domains/*/planners/ check it against the native planner on many more
        k = 2 if backend == "python" else len(goals)
        got = cost_matrix(get_planner(backend, domain=name), env, states, goals[:k])
        assert got.dtype == np.int64 and np.array_equal(got, want[:, :k]), backend


@pytest.mark.fd
def test_fast_downward_agrees_on_a_few_problems(world, plans):
    name, _, envs, _ = world
    fd = get_planner("fd", domain=name)
    for state, task, result in plans[:: max(1, len(plans) // 3)][:3]:
        ref = fd.solve(envs[0], state, task.goal())
        assert ref.solved and ref.cost == result.cost, (str(task), ref.stats)


def test_state_goal_is_satisfied_by_its_state(world):
    _, _, envs, states = world
    env = envs[0]
    for state in states:
        goal = env.state_goal(state)
        assert env.satisfies(state, goal)
        assert any(not env.satisfies(other, goal) for other in states if other != state)


def test_alternate_goal_states_satisfy_the_task_and_start_with_the_plans_end(world, plans):
    _, _, envs, _ = world
    env = envs[0]
    for state, task, result in plans:
        end = simulate(env, state, result.actions).end
        cands = env.alternate_goal_states(state, task, result.actions, end, 8)
        assert 1 <= len(cands) <= 8 and cands[0] == end
        assert len(set(cands)) == len(cands)
        for cand in cands:
            env.check_state(cand)
            assert env.satisfies(cand, task.goal())


def test_waypoints_replay_with_non_decreasing_costs(world, plans):
    _, _, envs, _ = world
    env = envs[0]
    for state, _, result in plans:
        points = env.waypoints(state, result.actions)
        costs = [w.cost for w in points]
        steps = [w.n_actions for w in points]
        assert costs == sorted(costs) and steps == sorted(set(steps))
        for w in points:
            trace = simulate(env, state, result.actions[: w.n_actions])
            assert (trace.end, trace.cost) == (w.state, w.cost)
        if points:
            assert points[-1].cost <= result.cost


def test_shard_columns_round_trip(world, tmp_path):
    _, _, envs, states = world
    env = envs[0]
    columns = env.encode_states(states)
    assert set(columns) == {c.name for c in env.state_columns()}
    for c in env.state_columns():
        want = (len(states),) if c.kind == "int16" else (len(states), c.width)
        assert columns[c.name].shape == want, c
    assert env.decode_states(columns) == states
    costs = np.arange(len(states) * len(env.tasks), dtype=np.int64).reshape(len(states), -1)
    path = shard_path(tmp_path, env.seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_shard(path, env, states, costs)
    back = read_shard(path)
    assert back.states == states and np.array_equal(back.task_costs, costs)
    assert back.env.to_json() == env.to_json()


def _edge_multiset(edges: np.ndarray) -> list:
    """The ``(src, dst)`` pairs of an edge index, sorted (the order of edges carries nothing)."""
    return sorted(map(tuple, edges.T.tolist()))


@pytest.mark.parametrize("robot", [False, True])
def test_graph_batch_equals_one_graph_at_a_time(world, robot):
    _, domain, envs, states = world
    env, enc = envs[0], domain.graph
    batch = enc.state_graphs(env, states, robot=robot)
    n, f = batch.n_nodes, enc.n_features
    assert batch.x.shape == (len(states), n, f) and batch.x.dtype == np.float32
    assert batch.static_edges.shape[0] == 2 and batch.static_edges.dtype == np.int64
    assert batch.dynamic_edges.shape[:2] == (len(states), 2)
    for b, state in enumerate(states):
        x, edges = enc.state_graph(env, state, robot=robot)
        bx, bedges = batch.graph(b)
        assert x.shape == (n, f) and edges.shape[0] == 2
        assert np.array_equal(x, bx) and _edge_multiset(edges) == _edge_multiset(bedges)


def test_pictures_are_written(world, plans, tmp_path):
    _, domain, envs, _ = world
    env = envs[0]
    state, _, result = plans[0]
    one = tmp_path / "scene.png"
    domain.render_png(one, env, state, result.actions)
    several = tmp_path / "sequence.png"
    domain.render_sequence(several, env, [Panel(state, result.actions, "a"), Panel(state)])
    for path in (one, several):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 1000
