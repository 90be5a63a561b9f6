"""The decision-mode fast path equals a slow, obviously-right construction: the env's per-step
graph, plan end states, exact goals and Alg. 1 enumeration against the batch encoder, the
simulator's replay, the goal parser and a plain recursion, step by step on random rollouts."""

import random
from types import SimpleNamespace

import numpy as np
import pytest

import antplan.gym as ag
from antplan.domains import get_domain
from antplan.domains.blockworld import goals
from antplan.domains.blockworld.world import Env as BlockworldEnv
from antplan.domains.blockworld.world import State
from markers import requires_native

pytestmark = requires_native
STEPS = 300


def _recursion(allowed):
    """Every injective choice of one location per block, lexicographic: the plain recursion."""
    out = []

    def rec(i, chosen):
        if i == len(allowed):
            out.append(tuple(chosen))
            return
        for loc in allowed[i]:
            if loc not in chosen:
                rec(i + 1, [*chosen, loc])

    rec(0, [])
    return out


def _allowed_plain(env, task, moving, free):
    target = {env.block(b): env.region(r) for b, r in task.directives}
    return [
        [f for f in free if b not in target or env.locations[f].region == target[b]] for b in moving
    ]


class _BatchGraphOnly:
    """The domain with its graph encoder's one-state fast path hidden."""

    def __init__(self, domain):
        self._domain = domain
        g = domain.graph
        self.graph = SimpleNamespace(n_features=g.n_features, state_graphs=g.state_graphs)

    def __getattr__(self, name):
        return getattr(self._domain, name)


def _rollout(env, steps, seed):
    policy, out = ag.RandomPolicy(seed), []
    obs, info = env.reset(seed=seed)
    out.append((obs, 0.0, False, False, info))
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(env, obs))
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
    return out


def _same(a, b, where=""):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif hasattr(a, "nodes") and hasattr(a, "edge_links"):  # GraphInstance
        for k in ("nodes", "edges", "edge_links"):
            _same(getattr(a, k), getattr(b, k), f"{where}.{k}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), where
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    else:
        assert type(a) is type(b) and a == b, (where, a, b)


OPTIONS = [
    {"mode": "decision"},
    {"mode": "decision", "prepare": True, "robot_node": True, "candidate_costs": True},
    {"mode": "primitive"},
    {"mode": "primitive", "prepare": True, "robot_node": True},
]


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: "-".join(map(str, o.values())))
def test_fast_env_equals_slow_construction(options, monkeypatch):
    kw = {"seeds": (0, 6), "length": 5, **options}
    fast = _rollout(ag.AntplanEnv(**kw), STEPS, 3)
    # the slow construction: batch graphs, every plan replayed through the simulator, exact
    # goals through the goal parser, Alg. 1's placements by the plain recursion
    monkeypatch.setattr(goals, "_enumerate", lambda allowed: iter(_recursion(allowed)))
    monkeypatch.setattr(goals, "_allowed", _allowed_plain)
    monkeypatch.setattr(BlockworldEnv, "_exact_goal", lambda self, state: None)
    slow_env = ag.AntplanEnv(validate=True, **kw)
    slow_env.domain = _BatchGraphOnly(slow_env.domain)
    slow = _rollout(slow_env, STEPS, 3)
    assert len(fast) == len(slow)
    for i, (a, b) in enumerate(zip(fast, slow, strict=True)):
        _same(a, b, f"step {i}")


def test_enumeration_equals_the_recursion():
    rng = random.Random(0)
    for _ in range(3000):
        base = sorted(rng.sample(range(12), rng.randint(0, 8)))
        allowed = [
            list(base) if rng.random() < 0.6 else sorted(rng.sample(range(12), rng.randint(0, 8)))
            for _ in range(rng.randint(0, 5))
        ]
        assert list(goals._enumerate(allowed)) == _recursion(allowed), allowed


def test_exact_goal_equals_the_parsed_goal():
    rng = np.random.default_rng(0)
    for seed in range(4):
        world = get_domain().generate(seed)
        for _ in range(50):
            state = world.random_state(rng)
            goal = world.state_goal(state)
            named = {
                world.blocks[b].name: world.place_names[loc] for b, loc in enumerate(state.blocks)
            }
            assert goal == world.state_goal(named)
            assert world.goal_spec(goal) == world._parse_goal(goal)
        bad = State((0, 0, *range(2, len(world.blocks))), world.start_place)
        with pytest.raises(Exception, match="goal puts both"):
            world.state_goal(bad)


def test_plan_end_equals_the_replay():
    from antplan.planning import get_planner
    from antplan.planning.simulate import simulate

    planner, rng = get_planner("native", domain="blockworld"), np.random.default_rng(1)
    for seed in range(4):
        world = get_domain().generate(seed)
        for _ in range(40):
            state = world.random_state(rng, robot=int(rng.integers(world.n_locations + 1)))
            goal = world.state_goal(world.random_state(rng))
            actions = planner.solve(world, state, goal).actions
            assert world.plan_end(state, actions) == simulate(world, state, actions).end
