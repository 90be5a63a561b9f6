"""State graphs (paper V-A): node layout and features of a hand-built state, both edge
directions, the robot node, a held block, and the vectorised builder against the loop oracle."""

import numpy as np
import pytest

from antplan.domains.blockworld import State, generate
from antplan.domains.blockworld.config import RGBA
from antplan.domains.blockworld.graph import (
    BLOCK_T,
    ENV_T,
    LOCATION_T,
    N_FEATURES,
    REGION_T,
    ROBOT_T,
    n_nodes,
    state_graph,
    state_graphs,
)


def _edges(ei):
    return {(int(a), int(b)) for a, b in ei.T}


def _hand_state(env):
    # Block i at location 2*i mod L (injective for this env), robot at block 0's location.
    locs = tuple((2 * i) % env.n_locations for i in range(len(env.blocks)))
    assert len(set(locs)) == len(locs)
    return State(locs, locs[0])


def test_nodes_and_features_of_a_hand_built_state(env):
    state = _hand_state(env)
    x, ei = state_graph(env, state)
    nr, nl, nb = len(env.regions), len(env.locations), len(env.blocks)
    assert x.shape == (1 + nr + nl + nb, N_FEATURES) and x.dtype == np.float32
    size = env.config.size
    types = x[:, :5].argmax(1)
    assert (x[:, :5].sum(1) == 1).all()
    assert list(types) == [ENV_T] + [REGION_T] * nr + [LOCATION_T] * nl + [BLOCK_T] * nb
    assert np.allclose(x[0, 5:], [0, 0, 0, 0, 0.5, 0.5])
    for i, reg in enumerate(env.regions):
        cx, cy = (reg.rect[0] + reg.rect[2]) / 2 / size, (reg.rect[1] + reg.rect[3]) / 2 / size
        assert np.allclose(x[1 + i, 5:9], RGBA[reg.colour])
        assert np.allclose(x[1 + i, 9:], [cx, cy])
    for li, loc in enumerate(env.locations):
        row = x[1 + nr + li]
        assert np.allclose(row[5:9], RGBA[env.regions[loc.region].colour])
        assert np.allclose(row[9:], np.array(loc.xy) / size)
    for bi, blk in enumerate(env.blocks):
        row = x[1 + nr + nl + bi]
        assert np.allclose(row[5:9], RGBA[blk.colour])
        assert np.allclose(row[9:], np.array(env.locations[state.blocks[bi]].xy) / size)
    assert ((x[:, 9:] >= 0) & (x[:, 9:] <= 1)).all()


def test_containment_edges_in_both_directions(env):
    state = _hand_state(env)
    _, ei = state_graph(env, state)
    edges = _edges(ei)
    nr, nl = len(env.regions), len(env.locations)
    assert ei.shape[1] == len(edges) == 2 * (nr + nl + len(env.blocks))  # one pair per containment
    assert all((b, a) in edges for a, b in edges)
    for i, reg in enumerate(env.regions):
        assert (0, 1 + i) in edges and (1 + i, 0) in edges
        for li in reg.locations:
            assert (1 + i, 1 + nr + li) in edges and (1 + nr + li, 1 + i) in edges
    for bi, loc in enumerate(state.blocks):
        assert (1 + nr + loc, 1 + nr + nl + bi) in edges
        assert (1 + nr + nl + bi, 1 + nr + loc) in edges
    # a free location has exactly one neighbour (its region)
    free = next(li for li in range(nl) if li not in state.blocks)
    assert sum(1 for a, b in edges if b == 1 + nr + free) == 1


def test_robot_node_links_to_its_place(env):
    state = _hand_state(env)
    x, ei = state_graph(env, state, robot=True)
    r = x.shape[0] - 1
    assert x.shape[0] == n_nodes(env, robot=True) == n_nodes(env) + 1
    assert x[r, ROBOT_T] == 1 and np.allclose(x[r, 5:9], 0)
    loc_node = 1 + len(env.regions) + state.robot
    assert {(r, loc_node), (loc_node, r)} <= _edges(ei)
    at_start = State(state.blocks, env.start_place)
    x2, ei2 = state_graph(env, at_start, robot=True)
    assert {(r, 0), (0, r)} <= _edges(ei2)
    assert np.allclose(x2[r, 9:], np.array(env.start) / env.config.size)


def test_held_block_takes_the_robot_place(env):
    base = _hand_state(env)
    blocks = list(base.blocks)
    place = blocks[1]
    blocks[1] = -1
    held = State(tuple(blocks), place, 1)
    env.check_state(held)
    nr, nl = len(env.regions), len(env.locations)
    bnode = 1 + nr + nl + 1
    x, ei = state_graph(env, held)
    assert not any(bnode in e for e in _edges(ei))
    assert np.allclose(x[bnode, 9:], np.array(env.locations[place].xy) / env.config.size)
    x, ei = state_graph(env, held, robot=True)
    assert {(x.shape[0] - 1, bnode), (bnode, x.shape[0] - 1)} <= _edges(ei)


@pytest.mark.parametrize("robot", [False, True])
def test_vectorised_graphs_equal_the_oracle(robot):
    env = generate(7)
    rng = np.random.default_rng(3)
    states = [
        env.random_state(rng, robot=int(rng.integers(env.n_locations + 1))) for _ in range(40)
    ]
    b = list(states[0].blocks)
    b[2], where = -1, b[2]
    states.append(State(tuple(b), where, 2))  # a held block (padded dynamic edges)
    g = state_graphs(env, states, robot)
    assert g.x.shape == (len(states), n_nodes(env, robot), N_FEATURES)
    for i, s in enumerate(states):
        x, ei = state_graph(env, s, robot)
        x2, ei2 = g.graph(i)
        assert np.array_equal(x, x2)
        assert sorted(_edges(ei)) == sorted(_edges(ei2)) and ei.shape == ei2.shape


def test_the_domain_encoder_is_this_module():
    from antplan.core.domain import GraphBatch, GraphEncoder
    from antplan.domains import get_domain
    from antplan.domains.blockworld import graph

    enc = get_domain("blockworld").graph
    assert isinstance(enc, GraphEncoder)
    assert enc.feature_schema_version == graph.FEATURE_SCHEMA_VERSION
    assert enc.n_features == N_FEATURES
    env = generate(2)
    g = enc.state_graphs(env, [env.initial_state])
    assert isinstance(g, GraphBatch)
    x, ei = enc.state_graph(env, env.initial_state)
    assert np.array_equal(g.graph(0)[0], x) and _edges(g.graph(0)[1]) == _edges(ei)
    # padded dynamic slots hold n_nodes, as the protocol says
    s = env.initial_state
    b = list(s.blocks)
    b[0], where = -1, b[0]
    g = enc.state_graphs(env, [State(tuple(b), where, 0)])
    assert (g.dynamic_edges == g.n_nodes).any() and (g.dynamic_edges <= g.n_nodes).all()


def test_native_batch_equals_the_numpy_batch(monkeypatch):
    """Hand-empty states without a robot node take one native call: the same arrays."""
    import antplan.domains.blockworld.graph as graph

    assert graph._native_graphs is not None
    for seed in (0, 4):
        env = generate(seed)
        rng = np.random.default_rng(seed)
        states = [env.random_state(rng, robot=int(rng.integers(env.n_locations + 1)))
                  for _ in range(30)]  # fmt: skip
        fast = graph.state_graphs(env, states)
        with monkeypatch.context() as m:
            m.setattr(graph, "_native_graphs", None)
            slow = graph.state_graphs(env, states)
        assert fast.x.dtype == slow.x.dtype and np.array_equal(fast.x, slow.x)
        assert np.array_equal(fast.dynamic_edges, slow.dynamic_edges)
        assert np.array_equal(fast.static_edges, slow.static_edges)
