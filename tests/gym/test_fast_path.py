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


def test_sequence_setup_equals_evaluate():
    from antplan.experiments.evaluate import sequence_setup

    env = ag.AntplanEnv(seeds=(0, 8), length=7, experiment_seed=5)
    for e in range(8):
        w = env._world(e)
        for s in [*range(150), 2**31 - 1, 987654321]:
            assert env._sequence_setup(w, s) == sequence_setup(env.config, w.env, s), (e, s)


def _decisions(n_worlds=6, per_world=40):
    """(world, state, task) triples: random start states, and states some plans ended in."""
    from antplan.planning import get_planner

    planner, rng = get_planner("native", domain="blockworld"), np.random.default_rng(7)
    for seed in range(n_worlds):
        world = get_domain().generate(seed)
        tasks = [t for t, _ in world.tasks]
        for i in range(per_world):
            state = world.random_state(rng, robot=int(rng.integers(world.n_locations + 1)))
            if i % 3 == 0:  # a state a plan ended in (robot on a location)
                task = tasks[int(rng.integers(len(tasks)))]
                state = world.plan_end(state, planner.solve(world, state, task.goal()).actions)
            yield world, state, tasks[int(rng.integers(len(tasks)))], planner


@pytest.mark.parametrize("limit,keep", [(5000, 64), (3, 2), (1, 1), (6, 64)])
def test_native_decision_equals_planner_and_alg1(limit, keep):
    """The one-call decision (myopic plan, end state, G_tau incl. the capped sampling, plans to
    candidates) against the planner's solve, the simulator and env.alternate_goal_states."""
    from antplan.planning.simulate import simulate

    for world, state, task, planner in _decisions():
        d = planner.decide(world, state, task, task.goal(), limit, keep)
        ref = planner.solve(world, state, task.goal())
        assert d.cost == ref.cost and d.actions == tuple(ref.actions)
        assert d.end == simulate(world, state, ref.actions).end
        cands = world.alternate_goal_states(state, task, ref.actions, d.end, limit)
        assert d.total == len(cands) and d.candidates == cands[:keep]
        enc = world.encode_states(cands[:keep])
        cols = d.columns()
        assert np.array_equal(cols["blocks"], enc["blocks"])
        assert np.array_equal(cols["robot"], enc["robot"])
        for i in range(1, len(d.candidates)):
            p, c = d.plan_to(i), d.candidates[i]
            r = planner.solve(world, state, world.state_goal(c))
            assert p.cost == r.cost and p.actions == tuple(r.actions)
            assert p.end == simulate(world, state, r.actions).end


def test_native_graph_equals_the_encoder():
    encoder = get_domain().graph
    for world, state, task, planner in _decisions(4, 30):
        d = planner.decide(world, state, task, task.goal(), 5000, 4)
        for s in (state, d.end):
            x, links, n_static = encoder.single_state_graph(world, s, False)
            fast = d.graph(s)
            if s.held >= 0:
                assert fast is None
                continue
            kinds = np.zeros(len(links), dtype=np.int64)
            kinds[n_static:] = 1
            for got, want in zip(fast, (x, kinds, links), strict=True):
                assert got.dtype == want.dtype and np.array_equal(got, want)
